%YAML:1.0
---
# Camera faults on the square: 30 % frame drops for 5 s, a 1.5 s stall, an exposure jump.
name: fault_camera
description: "square with camera frame drops, a stall and an exposure change"
duration_s: 60
seed: 9
settle_s: 8
height_sp_m: 15
targets:
  - name: car
    followed: 1
    route: { kind: square, size_m: 40, speed_m_s: 3, accel_m_s2: 1.5, fillet_m: 2, start_s: 8 }
# The vehicle starts with the car on eps_d (one height ahead) as the follow error measures it: at
# the car's centre, 0.75 m above the ground, so 14.25 m behind at 15 m.
vehicle: { start_n_m: -32.25, start_e_m: -20, height_m: 15 }
fcu: { start_follow_s: 3 }
faults:
  - { kind: camera_drop, start_s: 15, duration_s: 5, value: 0.3 }
  - { kind: camera_stall, start_s: 25, duration_s: 1.5 }
  - { kind: exposure, start_s: 35, duration_s: 6, value: 1.5 }
pass: { max_lost_s: 4, follow_max_max: 0.6, max_heap_after_init: 0 }
