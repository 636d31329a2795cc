%YAML:1.0
---
# The square with a 4 m/s mean wind from the west and 1.5 m/s gusts: attitude excursions the
# virtual-frame controller must reject.
name: gusts
description: "paper square in 4 m/s wind with 1.5 m/s gusts"
duration_s: 75
seed: 7
settle_s: 8
height_sp_m: 15
targets:
  - name: car
    followed: 1
    route: { kind: square, size_m: 40, speed_m_s: 3, accel_m_s2: 1.5, fillet_m: 2, start_s: 8 }
# The vehicle starts with the car on eps_d (one height ahead) as the follow error measures it: at
# the car's centre, 0.75 m above the ground, so 14.25 m behind at 15 m.
vehicle: { start_n_m: -32.25, start_e_m: -20, height_m: 15, wind_e_m_s: 4, gust_sigma_m_s: 1.5, gust_tau_s: 2 }
fcu: { start_follow_s: 3 }
pass: { max_lost_s: 0.5, follow_rms_max: 0.08, follow_max_max: 0.35, max_heap_after_init: 0 }
