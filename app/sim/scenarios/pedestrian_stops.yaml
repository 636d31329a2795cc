%YAML:1.0
---
# A person walks a 24 m square and stands still for 5 s at every corner; the vehicle follows
# from 10 m. The vehicle starts with the walker's centre (0.9 m up) on eps_d.
name: pedestrian_stops
description: "a walker at 1.4 m/s on a 24 m square, 5 s stop at every corner, followed from 10 m"
duration_s: 75
seed: 1
settle_s: 8
height_sp_m: 10
world:
  scatter:
    - { kind: tree, count: 12, center_n_m: 0, center_e_m: 0, area_m: 150, keep_out_m: 35 }
targets:
  - name: walker
    kind: person
    followed: 1
    route: { kind: square, center_n_m: 0, center_e_m: 0, size_m: 24, heading_deg: 0, speed_m_s: 1.4, accel_m_s2: 1.0, fillet_m: 0, start_s: 8, pause_s: 5 }
vehicle: { start_n_m: -21.1, start_e_m: -12, height_m: 10 }
fcu: { start_follow_s: 3 }
pass: { max_lost_s: 5, follow_rms_max: 0.12, max_heap_after_init: 0 }
