%YAML:1.0
---
# Sensor faults: rangefinder outliers and dropouts, stale attitude for 0.5 s, stale IMU, and
# the followed target hidden (occlusion fault) for 2 s.
name: fault_sensors
description: "square with rangefinder outliers/dropouts, stale attitude/IMU and a 2 s target occlusion"
duration_s: 60
seed: 11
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
  - { kind: range_outliers, start_s: 12, duration_s: 8, value: 0.1 }
  - { kind: range_dropout, start_s: 22, duration_s: 3, value: 0.5 }
  - { kind: attitude_stale, start_s: 28, duration_s: 0.5 }
  - { kind: imu_stale, start_s: 32, duration_s: 2 }
  - { kind: target_occlusion, start_s: 40, duration_s: 2 }
pass: { max_lost_s: 5, follow_max_max: 0.6, max_heap_after_init: 0 }
