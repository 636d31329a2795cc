%YAML:1.0
---
# Kestrel's configuration for the bundled kestrel-sim scenarios (each scenario names it with
# `app_config: app/kestrel_sim.yaml`). Only what differs from the firmware defaults
# (app/kestrel/kestrel.example.yaml) is listed; kestrel-sim itself sets the camera size, fps,
# field of view and mount from the scenario, and the height setpoint from `height_sp_m`.
# Why each override (measured on `square`, seed 1; see app/sim/scenarios/README.md):
frontend:
  # A 3 m/s car 15-20 m ahead moves 0.7-1.4 px per frame at 30 Hz; the default eta1 (2 px)
  # labels it static while the vehicle hovers (no parallax geometry), so it was never
  # acquired. The rendered ground's KLT transfer noise is ~0.07-0.1 px RMS (the default
  # 0.5 px models real footage): eta1 0.5 px and noise 0.2 px keep >= 4 sigma of margin.
  eta1_px: 0.5
  noise_px: 0.2
  # Multi-view parallax evidence (on by default since 189a6c2) made the followed car drop
  # out every ~1 s in square (lost 57 s of 75 with it, 0 s without, same config otherwise).
  # Reported to the front-end owner; off here until that is understood. (2026-12-17, with the
  # far link below: square seed 1 RMS 0.097 and never lost, but over the 49 runs 332.3 s lost
  # against 244.3: crossing 25.1 against 0.9, figure8 62.1 against 12.2. 2026-12-18, with the
  # eighth session's config: 191.7 s against 149.7, square seeds 1-4 RMS 0.13-0.23, 70 failed
  # checks against 48; stop_and_go alone gains, 2.8 s against 21.5, RMS 0.111 against 0.137.)
  multi_view: false
  # Flow-aware far link of the moving-feature clusters (clustering.h; firmware default off).
  # A slowly moving car (the start of square, a restart after a stop) has moving features only
  # at its two ends, ~70 px apart at 21 m, its body between them labelled static: with the
  # 30 px link they were two clusters, and the measurement jumped between the ends (0.15 of
  # the plane) frame to frame, so R-RANSAC formed the track late (square: followed at 9.37 s,
  # the car started at 8.0 s). Features up to 60 px apart now join when their compensated flows
  # agree within 0.7 px/frame; a crossing car's flow differs by ~3 px/frame and stays apart.
  # (cluster_radius_px 45 instead merged the crossing car: crossing 17.9 s lost against 1.4.)
  # Full length, 49 runs (10 scenarios x 2-6 seeds, occlusion 1-6), lost s against the link off:
  #   all 244.3 against 228.6; without occlusion 110.9 against 119.8;
  #   stop_and_go 36.1 against 68.8 (4.7-6.9 s a seed, criterion 8); square seeds 1-4 max
  #   0.217-0.230 against 0.248-0.278 (criterion 0.25), RMS 0.099-0.103 against 0.106-0.111;
  #   occlusion 133.4 against 108.8; fault_camera seed 1 30.9 against 1.0 s (after the 1.5 s
  #   stall the vehicle falls into a pitch oscillation and loses the car for good: hold).
  #   Failed pass checks 66 against 74. flow tol 0.4: stop_and_go 81.2, all 278.1.
  cluster_far_px: 60
  cluster_flow_tol_px: 0.7
  # A measurement is the midpoint of its features' extent, not their centroid (clustering.h,
  # firmware default 0): seen from behind, the car's features crowd on its near face, and the
  # centroid lay ~0.055 of the virtual plane short of the car on every straight of square
  # (seed 1: straights RMS 0.060 -> 0.017). Alone, 49 runs: crossing RMS 0.068 -> 0.045,
  # straight_past_structure 0.065 -> 0.043, but square seed 4 lost 0.17 s at the start and
  # occlusion lost 118.4 s against 83.6 (a car half under a tree: its visible half's midpoint).
  cluster_box_weight: 1
tracker:
  # A measurement narrower than its track's extent saw part of the target (tracker_params.h,
  # firmware default 0): scale x the missing width^2 joins its variance. With the box midpoint
  # above, 0.25 kept square seed 4's start (RMS 0.076, 0 s lost, against 0.096 and 0.17 s).
  # Under a canopy the visible half's midpoint lies short of the car and moves at half its
  # speed; the track followed it and the vehicle braked at 3 m/s^2 (occlusion seed 5, 19.0 s).
  # 10 lets the track ride on its own velocity there. 49 runs (with every other key here):
  # scale 0.25 / 4 / 10 / 20: lost 171.9 / 161.2 / 133.0 / 151.2 s, occlusion 128.7 / 115.7 /
  # 76.6 / 94.0 s (seeds 1 and 3 at 10: 2.07 and 3.10 s), stop_and_go 12.5 / 13.5 / 17.9 / 20.2 s,
  # crossing 1.0 / 1.5 / 4.3 / 1.5 s, fault_camera 3.3 / 3.9 / 6.7 / 6.2 s, square seeds 1-4
  # RMS 0.052-0.056 at 0.25 and 0.054-0.058 at 10; failed pass checks 47 / 53 / 54 / 53.
  # A per-seed chaos runs through occlusion: 2 / 0.25 lost 112.9 / 128.7 s.
  partial_var_scale: 10
  # A new track's velocity from its measurement's own flow as well as R-RANSAC's position fit
  # (tracker_params.h, firmware default 0). With the vehicle starting on eps_d, square seed 4's
  # track was born at 0.28/s for a car at 0.04/s (its box midpoint jumping while half of it was
  # labelled moving), coasted off its measurements and was lost 0.67 s. 49 runs, with the starts
  # on eps_d (scenarios README, "The start on eps_d"), 4e-4 against 0: square seeds 1-4 RMS
  # 0.042-0.045, never lost (0.045-0.052, seed 4 0.67 s); lost 149.7 s; failed checks 48.
  # The same update on every scan lost 622 s over the 49 runs (old starts, against 149.6).
  birth_meas_vel_var: 0.0004
control:
  # LOS rate from the finite-difference target-velocity observer: the tracker's velocity is
  # homography-compensated (ground-relative), so eq. (14) with it adds the camera rotation
  # term twice and the loop limit-cycles in pitch (accel flipping +-3 m/s^2 every frame).
  los_rate: finite_diff
  # The observer differentiates the measured relative position (feature-centroid noise ~0.018
  # of the normalized plane, ~0.27 m at 15 m, per frame): with 0.3 s the target-velocity
  # estimate swung +-1 m/s and the accel setpoint jumped ~1 m/s^2 per frame. square, seeds
  # 1-3, full length (with eps_d_rotation_ff 0.5 on the measured yaw rate, tilt compensation
  # and FCU time sync; the feedforward now uses the yaw-rate setpoint, see follow_params.h):
  # fd_tau 0.3 -> follow RMS 0.17/0.14/0.19, lost 0.83/0.07/0.67 s; 0.5 -> 0.141/0.129/0.163,
  # lost 0.07/0/0.03 s, no ID switch; 0.7 -> 0.131/0.123/0.157, one run with 2 ID switches.
  fd_tau_s: 0.5
  # The low-pass observer passes dt/(tau+dt) of each one-frame difference (centroid noise x
  # 30 Hz) on, so the acceleration setpoint stepped by a median 0.56 m/s^2 per frame and the
  # body rates exceeded 1 rad/s for 32 % of the follow time (square seed 1, KESTREL_SIM_TRACE).
  # The alpha-beta filter on the relative position (follow_params.h), with the position law on
  # the filtered position: 0.18 m/s^2 and 2.4 %. The heading law keeps the low-pass estimate
  # (on the alpha-beta one: yaw RMS 0.171 on square seed 1, mean 0.280 over 29 runs).
  # Full length, square seeds 1-7: follow RMS 0.106/0.106/0.109/0.106/0.106/0.109/0.130 against
  # 0.111/0.106/0.121/0.107/0.104/0.120/0.110 (lowpass), yaw RMS 0.145/0.146/0.140/0.145/0.143/
  # 0.147/0.156 against 0.150/0.147/0.147/0.149/0.145/0.154/0.148; lost s summed over 45 runs
  # (9 scenarios, 3-7 seeds each): 311.3 against 310.4 (omega 3 and 4 on the first 29 runs:
  # 305.8 and 257.4 against 245.5, with more setpoint noise). The closed loop is chaotic: single
  # runs flip both ways (fault_camera seed 4 19.4 -> 1.9 s, stop_and_go seed 5 16.0 -> 45.0 s).
  fd_filter: alpha_beta
  # 2026-12-17 (sixth session): omega 3 (was 2) with the measurement's own velocity below.
  fd_omega_rps: 3.0
  fd_filter_position: true
  # The target's velocity as its measurement measured it (follow_params.h fd_meas_vel_tau_s,
  # firmware default off): the mean compensated flow of the cluster's features, mapped to the
  # ground, corrects the observer by dt / (0.1 s + dt) each frame. Together with omega 3 and
  # eps_d_rotation_ff 0.7 (both passed too much centroid noise on alone: see the scenarios
  # README, and the 49 runs below). Full length, 49 runs (10 scenarios x 2-6 seeds, occlusion
  # 1-6), lost s against the previous config (flow 0, omega 2, ff 0.5, with the far link):
  #   all 181.5 against 244.3; occlusion 83.6 against 133.4; stop_and_go 50.2 against 36.1
  #   (6.1-9.7 s a seed); fault_camera 4.6 against 33.1; the rest 43.1 against 41.7.
  #   square seeds 1-4 follow RMS 0.078-0.080 against 0.099-0.103, max 0.217-0.230, yaw RMS
  #   0.130-0.136 against 0.143-0.146; fast RMS 0.413 against 0.535; failed pass checks 61
  #   against 66. ff 0.7 and omega 3 without the flow: square 0.082/0.086 (seeds 1/2), and the
  #   49 runs of the previous session with them lost 280.8 s (gusts 36.6, fault_camera 17.1).
  #   ff 1.0 with the flow: square 0.114/0.123, lost 0.57/0.17 s. omega 4 with the flow: all 219.9 (occlusion 128.2), failed checks 64.
  fd_meas_vel_tau_s: 0.1
  # The rotating eps_d feedforward (follow_params.h; firmware default 0.5): 0.7 with the flow
  # above (the 49 runs there); 0.85 with the box midpoint and the partial-measurement variance
  # (tracker below, at 0.25 then): square seeds 1-4 RMS 0.053-0.064 against 0.066-0.076 with 0.7, the 4
  # corners of seed 1 int |e|^2 dt 0.028 a corner against 0.057; 49 runs 176.2 s lost (47.5
  # without occlusion, against 86.9 with the previous config), stop_and_go 14.2 s against
  # 43.8, followed-ID switches 68 against 168. 1.0: square seeds 1-3 lost 0.07-0.10 s.
  eps_d_rotation_ff: 0.85
  # The observer's start and its coasting (firmware defaults, listed for the record): fd_seed
  # track starts it from the tracker's ground-relative velocity (the first one-frame difference
  # read 3-7 m/s of phantom target velocity at engage: figure8 flew away from the car and lost
  # it for good, 52.7 s); fd_hold_coasting holds it while the followed track coasts (a stopped
  # car's coasted track read 6.8 m/s). Full length, 5-7 seeds per scenario, against the
  # previous start (difference, coasted positions differentiated): lost s summed over 39 runs
  # (10 scenarios; occlusion, ~22 s on every seed either way, left out)
  # 197 against 217; square seed 1 0 s / RMS 0.116 / yaw 0.145 against 0.13 s / 0.137 / 0.154.
  # measurement (2026-12-17): the measurement's own flow velocity when there is one. A track
  # born while the car starts from rest had a velocity fitted to a few frames of a moving
  # centroid: square seed 4 started the observer at 1.7 m/s backwards, and the heading law
  # yawed towards 3.1 rad with the eps_d feedforward pushing sideways at 3 m/s^2 (max 0.255).
  # 49 runs (partial_var_scale 0.25 then): 171.9 s lost (43.2 without occlusion) against 176.2
  # (47.5); square seeds 1-4 RMS 0.052-0.056, max 0.173-0.231; failed pass checks 47 against 54.
  fd_seed: measurement
  fd_hold_coasting: true
  # Drag feedforward (follow_params.h) with the sim vehicle's own coefficients (hal/sim/vehicle.h:
  # drag 0.15 N/(m/s) + 0.05 N/(m/s)^2 on 1.5 kg). Without it the vehicle trails the car on
  # every straight. Full length, square seeds 1-7: follow RMS 0.111/0.106/0.121/0.107/0.104/
  # 0.120/0.110 against 0.116/0.113/0.173/0.115/0.121/0.134/0.346, lost 0.97 s against 7.07 s
  # in all; 20 runs of 10 scenarios: lost 58.8 s against 113.6 s (stop_and_go seed 3: 24.0
  # against 12.8 s, the one clear loss).
  drag_ff_lin_per_s: 0.1
  drag_ff_quad_per_m: 0.033
  # Slower heading alignment: turning the vehicle at 1 rad/s onto a 90-deg corner swings the
  # target out of the 70-deg field of view before the position law has moved the vehicle
  # (lost at every corner). 0.3 rad/s with k_yaw 0.8: never lost in square.
  yaw_rate_max_rps: 0.3
  k_yaw: 0.8
  # A stopped target is not "moving" (no measurement). The stationary check (algo/stationary,
  # firmware default on) holds it while its features are still tracked; when it cannot, the
  # target is lost, the vehicle hovers in `lost` (a hold setpoint) and resumes when the target
  # moves again. stop_and_go stops 4 s at
  # each corner; the firmware default 3 s turned every stop into a permanent hold (re-engage
  # needed). 6 s covers a 4 s stop plus re-acquisition; the setpoint while lost is the same hold.
  lost_timeout_s: 6.0
  # keep_in_view stays off (firmware default): over 29 runs (10 scenarios, 2-3 seeds, fast at 45
  # deg) lost s summed 208.1 with it against 222.9 without, all of the gain in fast (38 against
  # 42 s a run: the car stays in view longer, the vehicle still falls behind); the rest 93.0
  # against 94.6, chaotic both ways. Guarding the whole image (not only the top edge) refused the
  # braking at stop_and_go's stops: 256.5.
  # Riding through a hidden target (follow_params.h): lost for target reasons after >= 4 s of
  # following, the vehicle flies on for 3 s at the target's last velocity, decaying with 6 s,
  # the heading held while the target coasts; then the hold. Lost s, full length (never acquired
  # counts the whole run): 29 runs (10 scenarios x 2-3 seeds, fast at 30 deg) 61.9 against 94.6;
  # occlusion seeds 5/1/2/3 13.7/13.0/14.7/11.0 against 23.1/23.4/23.1/22.9; 16 more runs (other
  # seeds, occlusion 4 and 6 among them) 102.9 against 133.2. stop_and_go stays chaotic (seeds
  # 3/4/5/6: 10.2/17.8/10.8/28.8 against 15.0/7.9/45.0/15.8). A stopped target is lost the same
  # way as a hidden one: without the decay seed 3 flew past the stopping car (55.1 s); with 1.5 s
  # occlusion gained little (83.7 against 92.5 over its 4 seeds). After 2 s of following instead
  # of 4, gusts seed 2 flew off on a false track followed before the car moved (never acquired).
  # The velocity flown is checked (firmware defaults, listed for the record): it is low-passed
  # with 1 s, and not flown if the estimate left the low-pass by more than 1.5 m/s in the last
  # second. In stop_and_go seed 3 (with eps_d_rotation_ff 0.7) the stopped car's estimate jumped
  # to 3.9 m/s sideways while the vehicle braked, and the vehicle flew 9 m away on it.
  # Lost s, full length, against the unchecked velocity:
  #   29 runs: 55.9 against 61.9 (stop_and_go seeds 1/2/3: 5.7/9.5/8.7 against 10.7/7.9/10.2);
  #   16 more runs: 56.7 against 102.8 (stop_and_go 4/5/6: 7.4/7.9/9.2 against 17.8/10.8/28.8);
  #   occlusion seeds 1/2/3/5: 52.8 against 52.4;
  #   all 49: 165.4 against 217.1.
  # stop_and_go seeds 1-6 with tol 1.0 / 1.5 / 2.0 m/s: 58.1 / 48.4 / 59.2 s against 86.2.
  # square seed 1 is byte-identical.
  lost_continue_tau_s: 1.0
  lost_continue_tol_mps: 1.5
  lost_continue_s: 3.0
  lost_continue_after_s: 4.0
  lost_continue_decay_s: 6.0
  yaw_hold_coasting: true
