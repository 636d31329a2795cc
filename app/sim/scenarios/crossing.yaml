%YAML:1.0
---
# A distractor car crosses the followed car's path at right angles (same colour family), plus a
# walking person far off: selection must stay on the followed target (no ID switch).
name: crossing
description: "followed car on a straight road, a distractor crosses in front of it"
duration_s: 45
seed: 4
settle_s: 8
height_sp_m: 15
targets:
  - name: car
    followed: 1
    route: { kind: line, center_n_m: -50, center_e_m: 0, size_m: 150, heading_deg: 0, speed_m_s: 3, start_s: 8, loop: 0 }
  - name: distractor
    bgr: [60, 60, 170]
    grey: 70
    route: { kind: line, center_n_m: -5, center_e_m: -40, size_m: 100, heading_deg: 90, speed_m_s: 4, start_s: 10, loop: 0 }
  - name: walker
    kind: person
    route: { kind: random, center_n_m: -10, center_e_m: 25, size_m: 20, speed_m_s: 1.2, start_s: 0 }
# The vehicle starts with the car on eps_d (one height ahead) as the follow error measures it: at
# the car's centre, 0.75 m above the ground, so 14.25 m behind at 15 m.
vehicle: { start_n_m: -64.25, start_e_m: 0, height_m: 15 }
fcu: { start_follow_s: 3 }
pass: { max_lost_s: 1.0, follow_rms_max: 0.1, max_id_switches: 0, max_heap_after_init: 0 }
