%YAML:1.0
---
# An 8 m/s car on a 60 m square (large fillets so the car can turn at speed).
name: fast
description: "single target at 8 m/s on a 60 m square"
app_config: app/kestrel_sim.yaml
duration_s: 60
seed: 6
settle_s: 8
height_sp_m: 15
world: { ground_size_m: 240, texel_m: 0.06 }
targets:
  - name: car
    followed: 1
    route: { kind: square, size_m: 60, speed_m_s: 8, accel_m_s2: 2.5, fillet_m: 8, start_s: 8 }
vehicle: { start_n_m: -45, start_e_m: -30, height_m: 15 }
fcu: { start_follow_s: 3 }
pass: { max_lost_s: 1.0, follow_rms_max: 0.15, follow_max_max: 0.6, max_heap_after_init: 0 }
