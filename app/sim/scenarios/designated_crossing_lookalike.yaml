%YAML:1.0
---
# The operator designates a car driving north (MAV_CMD_CAMERA_TRACK_POINT at its image centre);
# a car of the same colour and size crosses east 2.5 m behind it, between the vehicle (one
# height behind the designated car) and the car, overlapping it in the image; later a second one
# crosses west 1.5 m ahead of it.
name: designated_crossing_lookalike
description: "a look-alike of the designated car crosses between the vehicle and the car, then another"
duration_s: 40
seed: 1
settle_s: 15
height_sp_m: 15
targets:
  - name: car
    followed: 1
    route: { kind: line, center_n_m: -40, center_e_m: 0, size_m: 105, heading_deg: 0, speed_m_s: 3, accel_m_s2: 1.5, start_s: 8, loop: 0 }
  - name: lookalike_east
    route: { kind: line, center_n_m: -10, center_e_m: -40, size_m: 80, heading_deg: 90, speed_m_s: 5, start_s: 10.6, loop: 0 }
  - name: lookalike_west
    route: { kind: line, center_n_m: 14, center_e_m: 40, size_m: 80, heading_deg: 270, speed_m_s: 5, start_s: 17.25, loop: 0 }
vehicle: { start_n_m: -54.25, start_e_m: 0, height_m: 15 }
designate:
  - { t: 11, as: point }
pass: { max_lost_s: 1.0, follow_rms_max: 0.1, max_switches_to_other: 0, max_heap_after_init: 0 }
