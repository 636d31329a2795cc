%YAML:1.0
---
# Two cars of the same colour drive north side by side, 3.5 m apart; the followed one (the one
# straight ahead of the vehicle at the start) turns right at 10 m north, its twin drives on.
name: side_by_side_turnoff
description: "two look-alike cars side by side; the followed one turns off, its twin drives on"
duration_s: 60
seed: 1
settle_s: 8
height_sp_m: 15
targets:
  - name: car
    followed: 1
    route: { kind: waypoints, waypoints: [-60, 1.75, 10, 1.75, 10, 70], speed_m_s: 3, accel_m_s2: 1.5, fillet_m: 5, start_s: 8, loop: 0 }
  - name: twin
    route: { kind: line, center_n_m: -60, center_e_m: -1.75, size_m: 125, heading_deg: 0, speed_m_s: 3, accel_m_s2: 1.5, start_s: 8, loop: 0 }
vehicle: { start_n_m: -74.25, start_e_m: 1.75, height_m: 15 }
fcu: { start_follow_s: 3 }
pass: { max_lost_s: 1.0, follow_rms_max: 0.1, max_id_switches: 0, max_heap_after_init: 0 }
