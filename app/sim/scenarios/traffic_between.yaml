%YAML:1.0
---
# The followed car drives north across an east-west road just as four cars cross on it, so the
# crossing traffic passes between the vehicle (one height behind) and the car it follows.
name: traffic_between
description: "followed car crosses a road with traffic passing between the vehicle and the car"
duration_s: 50
seed: 1
settle_s: 8
height_sp_m: 15
targets:
  - name: car
    followed: 1
    route: { kind: line, center_n_m: -50, center_e_m: 0, size_m: 115, heading_deg: 0, speed_m_s: 3, accel_m_s2: 1.5, start_s: 8, loop: 0 }
  - name: east1
    route: { kind: line, center_n_m: 1.5, center_e_m: -45, size_m: 90, heading_deg: 90, speed_m_s: 5, start_s: 17, loop: 0 }
  - name: west1
    bgr: [200, 200, 200]
    grey: 190
    route: { kind: line, center_n_m: -1.5, center_e_m: 45, size_m: 90, heading_deg: 270, speed_m_s: 5, start_s: 19, loop: 0 }
  - name: east2
    bgr: [40, 120, 40]
    grey: 110
    route: { kind: line, center_n_m: 1.5, center_e_m: -45, size_m: 90, heading_deg: 90, speed_m_s: 5, start_s: 22, loop: 0 }
  - name: west2
    route: { kind: line, center_n_m: -1.5, center_e_m: 45, size_m: 90, heading_deg: 270, speed_m_s: 5, start_s: 24, loop: 0 }
vehicle: { start_n_m: -64.25, start_e_m: 0, height_m: 15 }
fcu: { start_follow_s: 3 }
pass: { max_lost_s: 1.0, follow_rms_max: 0.1, max_id_switches: 0, max_heap_after_init: 0 }
