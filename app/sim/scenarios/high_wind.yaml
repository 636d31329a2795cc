%YAML:1.0
---
# The paper's square flown at 30 m in 7 m/s wind with 2 m/s gusts: a smaller target in the
# image and a vehicle leaning into the wind. Starts with the car's centre on eps_d.
name: high_wind
description: "square at 30 m in 7 m/s wind with 2 m/s gusts"
duration_s: 75
seed: 1
settle_s: 8
height_sp_m: 30
world:
  ground_size_m: 240
  scatter:
    - { kind: tree, count: 14, center_n_m: 0, center_e_m: 0, area_m: 180, keep_out_m: 45 }
targets:
  - name: car
    followed: 1
    route: { kind: square, center_n_m: 0, center_e_m: 0, size_m: 40, heading_deg: 0, speed_m_s: 3, accel_m_s2: 1.5, fillet_m: 2, start_s: 8 }
vehicle: { start_n_m: -49.25, start_e_m: -20, height_m: 30, wind_e_m_s: 7, gust_sigma_m_s: 2, gust_tau_s: 2 }
fcu: { start_follow_s: 3 }
pass: { max_lost_s: 1.0, follow_rms_max: 0.08, follow_max_max: 0.35, max_heap_after_init: 0 }
