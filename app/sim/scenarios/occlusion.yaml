%YAML:1.0
---
# The car drives under a row of trees: seen from 15 m it disappears under the canopies for a
# second or two at a time; the tracker must coast and re-associate (lost time while hidden is
# reported separately in summary.json).
name: occlusion
description: "straight road under a row of trees (target hidden under canopies)"
duration_s: 45
seed: 5
settle_s: 8
height_sp_m: 15
world:
  structures:
    - { kind: tree, north_m: -20, east_m: 1.5, height_m: 3.5, canopy_radius_m: 3.2 }
    - { kind: tree, north_m: 2, east_m: -1.5, height_m: 3.5, canopy_radius_m: 3.0 }
    - { kind: tree, north_m: 25, east_m: 1.0, height_m: 3.5, canopy_radius_m: 3.4 }
targets:
  - name: car
    followed: 1
    route: { kind: line, center_n_m: -50, center_e_m: 0, size_m: 150, heading_deg: 0, speed_m_s: 3, start_s: 8, loop: 0 }
# The vehicle starts with the car on eps_d (one height ahead) as the follow error measures it: at
# the car's centre, 0.75 m above the ground, so 14.25 m behind at 15 m.
vehicle: { start_n_m: -64.25, start_e_m: 0, height_m: 15 }
fcu: { start_follow_s: 3 }
pass: { max_lost_s: 6, follow_max_max: 0.6, max_heap_after_init: 0 }
