%YAML:1.0
---
# The vehicle follows the car in a straight line past tall buildings and poles next to the road:
# strong parallax (static features off the ground plane) that must not become targets.
name: straight_past_structure
description: "straight road past 15-25 m buildings and poles (parallax)"
duration_s: 45
seed: 8
settle_s: 8
height_sp_m: 15
world:
  structures:
    - { kind: box, north_m: -25, east_m: 12, length_m: 12, width_m: 8, height_m: 22 }
    - { kind: box, north_m: 5, east_m: -13, length_m: 10, width_m: 10, height_m: 18 }
    - { kind: box, north_m: 40, east_m: 11, length_m: 14, width_m: 9, height_m: 25 }
    - { kind: pole, north_m: -15, east_m: -5 }
    - { kind: pole, north_m: 15, east_m: 5 }
    - { kind: pole, north_m: 30, east_m: -5 }
targets:
  - name: car
    followed: 1
    route: { kind: line, center_n_m: -50, center_e_m: 0, size_m: 150, heading_deg: 0, speed_m_s: 3, start_s: 8, loop: 0 }
# The vehicle starts with the car on eps_d (one height ahead) as the follow error measures it: at
# the car's centre, 0.75 m above the ground, so 14.25 m behind at 15 m.
vehicle: { start_n_m: -64.25, start_e_m: 0, height_m: 15 }
fcu: { start_follow_s: 3 }
pass: { max_lost_s: 1.0, follow_rms_max: 0.1, max_id_switches: 0, max_heap_after_init: 0 }
