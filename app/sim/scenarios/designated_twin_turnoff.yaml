%YAML:1.0
---
# Two cars of the same colour drive north side by side, 3.5 m apart. The vehicle starts behind
# the twin (the car the closest-to-centre rule would pick); the operator designates the other
# one (MAV_CMD_CAMERA_TRACK_RECTANGLE around its image box), which turns right at 10 m north
# while its twin drives on.
name: designated_twin_turnoff
description: "two look-alike cars side by side; the designated one (not the one ahead) turns off, its twin drives on"
duration_s: 45
seed: 1
settle_s: 15
height_sp_m: 15
targets:
  - name: car
    followed: 1
    route: { kind: waypoints, waypoints: [-60, 1.75, 10, 1.75, 10, 60], speed_m_s: 3, accel_m_s2: 1.5, fillet_m: 5, start_s: 8, loop: 0 }
  - name: twin
    route: { kind: line, center_n_m: -60, center_e_m: -1.75, size_m: 125, heading_deg: 0, speed_m_s: 3, accel_m_s2: 1.5, start_s: 8, loop: 0 }
vehicle: { start_n_m: -74.25, start_e_m: -1.75, height_m: 15 }
designate:
  - { t: 11, as: rectangle }
pass: { max_lost_s: 1.0, follow_rms_max: 0.1, max_switches_to_other: 0, max_heap_after_init: 0 }
