%YAML:1.0
---
# The paper's "Results" experiment: one car drives a 40 m square (90 deg corners) at 3 m/s;
# the vehicle hovers at 15 m, the camera pitched 45 deg down; Kestrel finds the target before it
# starts moving (ground command at 3 s, target starts at 8 s).
name: square
description: "paper Results: single target on a 40 m square at 3 m/s, 15 m, camera 45 deg down"
duration_s: 75
seed: 1
settle_s: 8
turn_exclusion_s: 3
height_sp_m: 15
world:
  ground_size_m: 200
  texel_m: 0.06
  scatter:
    - { kind: tree, count: 14, center_n_m: 0, center_e_m: 0, area_m: 150, keep_out_m: 45 }
    - { kind: box, count: 5, center_n_m: 0, center_e_m: 0, area_m: 170, keep_out_m: 60 }
targets:
  - name: car
    kind: vehicle
    followed: 1
    bgr: [60, 60, 230]
    grey: 215
    route: { kind: square, center_n_m: 0, center_e_m: 0, size_m: 40, heading_deg: 0, speed_m_s: 3, accel_m_s2: 1.5, fillet_m: 2, start_s: 8 }
# The vehicle starts with the car on eps_d (one height ahead) as the follow error measures it: at
# the car's centre, 0.75 m above the ground, so 14.25 m behind at 15 m.
vehicle:
  start_n_m: -32.25
  start_e_m: -20
  height_m: 15
  start_yaw_deg: 0
fcu:
  start_follow_s: 3
pass:
  max_lost_s: 0
  follow_rms_max: 0.05
  follow_max_max: 0.25
  yaw_rms_max: 0.15
  max_heap_after_init: 0
  max_overruns: 0
  min_speedup: 3
