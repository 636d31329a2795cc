%YAML:1.0
---
# The car stops for 4 s at every corner of a 30 m square: the tracker must keep a stopped
# target (no motion, no moving features) and re-detect it when it drives off.
name: stop_and_go
description: "30 m square, 3 m/s, 4 s stop at every corner"
duration_s: 80
seed: 3
settle_s: 8
height_sp_m: 15
targets:
  - name: car
    followed: 1
    route: { kind: square, size_m: 30, speed_m_s: 3, accel_m_s2: 1.5, fillet_m: 0, start_s: 8, pause_s: 4 }
# The vehicle starts with the car on eps_d (one height ahead) as the follow error measures it: at
# the car's centre, 0.75 m above the ground, so 14.25 m behind at 15 m.
vehicle: { start_n_m: -29.25, start_e_m: -15, height_m: 15 }
fcu: { start_follow_s: 3 }
pass: { max_lost_s: 8, follow_rms_max: 0.12, follow_max_max: 0.5, max_heap_after_init: 0 }
