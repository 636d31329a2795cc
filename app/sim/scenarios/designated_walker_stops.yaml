%YAML:1.0
---
# The operator designates a walker (MAV_CMD_CAMERA_TRACK_RECTANGLE around its image box, 3 s
# after it starts walking); it walks a 24 m square and stands still 5 s at each corner. A second
# walker strolls nearby. No scripted follow command: the designation engages following.
name: designated_walker_stops
description: "a designated walker at 1.4 m/s, 5 s stops at the corners, another walker nearby, followed from 10 m"
duration_s: 58
seed: 1
settle_s: 15
height_sp_m: 10
world:
  scatter:
    - { kind: tree, count: 12, center_n_m: 0, center_e_m: 0, area_m: 150, keep_out_m: 35 }
targets:
  - name: walker
    kind: person
    followed: 1
    route: { kind: square, center_n_m: 0, center_e_m: 0, size_m: 24, heading_deg: 0, speed_m_s: 1.4, accel_m_s2: 1.0, fillet_m: 0, start_s: 8, pause_s: 5 }
  - name: stroller
    kind: person
    bgr: [160, 60, 40]
    grey: 120
    route: { kind: waypoints, waypoints: [-16, -4, 6, -4, 6, 14, -10, 14], speed_m_s: 1.0, accel_m_s2: 1.0, fillet_m: 1, start_s: 4, loop: 1 }
vehicle: { start_n_m: -21.1, start_e_m: -12, height_m: 10 }
fcu: { start_follow_s: -1 }
designate:
  - { t: 11, as: rectangle }
pass: { max_lost_s: 2, follow_rms_max: 0.12, max_switches_to_other: 0, max_heap_after_init: 0 }
