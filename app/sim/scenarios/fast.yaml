%YAML:1.0
---
# An 8 m/s car on a 60 m square (large fillets so the car can turn at speed).
name: fast
description: "single target at 8 m/s on a 60 m square"
duration_s: 60
seed: 6
settle_s: 8
height_sp_m: 15
world: { ground_size_m: 240, texel_m: 0.06 }
targets:
  - name: car
    followed: 1
    route: { kind: square, size_m: 60, speed_m_s: 8, accel_m_s2: 2.5, fillet_m: 8, start_s: 8 }
# The camera is tilted up to 30 deg down, as one mounts it for a fast target: holding 8 m/s takes
# about 16 deg of nose-down pitch against the vehicle's drag, and a body-fixed 45-deg camera then
# has the target near its top edge, where pitching more to catch up takes it out of the image.
camera: { pitch_down_deg: 30 }
# 14.25 m behind the car's start (the end of the corner fillet, 8 m past the square's corner):
# the target starts on eps_d as the follow error measures it, at the car's centre 0.75 m above
# the ground. (It started 23 m ahead, 0.61 off eps_d, before the car moved; then 15 m, 0.053 off.)
vehicle: { start_n_m: -36.25, start_e_m: -30, height_m: 15 }
fcu: { start_follow_s: 3 }
pass: { max_lost_s: 1.0, follow_rms_max: 0.15, follow_max_max: 0.6, max_heap_after_init: 0 }
