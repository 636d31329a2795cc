%YAML:1.0
---
# FCU link faults: UART byte loss and corruption, then a 4 s FCU heartbeat loss (Kestrel must
# report the FCU lost and disengage; the simulated FCU falls back to hover after 1 s without
# setpoints). The operator re-engages at 36 s (restart_follow_s): following must resume.
name: fault_link
description: "square with UART byte loss/corruption and an FCU heartbeat loss"
duration_s: 50
seed: 10
settle_s: 8
height_sp_m: 15
targets:
  - name: car
    followed: 1
    route: { kind: square, size_m: 40, speed_m_s: 3, accel_m_s2: 1.5, fillet_m: 2, start_s: 8 }
# The vehicle starts with the car on eps_d (one height ahead) as the follow error measures it: at
# the car's centre, 0.75 m above the ground, so 14.25 m behind at 15 m.
vehicle: { start_n_m: -32.25, start_e_m: -20, height_m: 15 }
fcu: { start_follow_s: 3, restart_follow_s: 36 }
faults:
  - { kind: uart_loss, start_s: 12, duration_s: 8, value: 0.002 }
  - { kind: uart_corrupt, start_s: 12, duration_s: 8, value: 0.002 }
  - { kind: heartbeat_loss, start_s: 30, duration_s: 4 }
pass: { max_heap_after_init: 0 }
