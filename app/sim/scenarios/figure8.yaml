%YAML:1.0
---
# A car drives a 50 m x 25 m figure-eight at 3 m/s: the turn never stops, so the heading
# controller is always catching up (yaw is not a pass criterion here).
name: figure8
description: "single target on a 50 m figure-eight at 3 m/s"
duration_s: 70
seed: 2
settle_s: 8
height_sp_m: 15
world:
  scatter:
    - { kind: tree, count: 12, area_m: 150, keep_out_m: 45 }
targets:
  - name: car
    followed: 1
    route: { kind: figure8, center_n_m: 0, center_e_m: 0, size_m: 50, heading_deg: 0, speed_m_s: 3, accel_m_s2: 1.5, start_s: 8 }
vehicle: { start_n_m: -15, start_e_m: 0, height_m: 15, start_yaw_deg: 45 }
fcu: { start_follow_s: 3 }
pass: { max_lost_s: 0.5, follow_rms_max: 0.08, follow_max_max: 0.35, max_heap_after_init: 0 }
