%YAML:1.0
---
# Kestrel configuration. Every key is optional; the value shown is the default (the compiled-in
# defaults: this file is written by `kestrel --print-config`, from the parameter tables).
# Comments stand on their own lines (OpenCV's YAML reader keeps a trailing '# ...' as part of
# a plain value). Check a file without flying:  kestrel --config kestrel.yaml --check-config

# the camera (hardware)
camera:
  # v4l2 | y4m (a YUV4MPEG2 file played as the camera, bench tests)
  source: v4l2
  # V4L2 device, or the .y4m path
  device: /dev/video0
  # image width [px, 16 .. 8192]
  width: 640
  # image height [px, 16 .. 8192]
  height: 480
  # frame rate [1/s, 1 .. 240]
  fps: 30.0
  # GREY | YUYV | NV12 (the Y plane is used; chroma for re-identification)
  pixel_format: YUYV
  # OpenCV or ROS calibration YAML (camera_matrix, distortion_coefficients, image size); empty: a
  # pinhole from hfov_deg
  calibration: ""
  # horizontal field of view when there is no calibration [deg, 10 .. 170]
  hfov_deg: 70.0

# the camera mount (hardware)
mount:
  # camera looking forward, pitched down from the body x axis [deg, -90 .. 90]
  pitch_down_deg: 45.0
  # roll about the optical axis [deg, -180 .. 180]
  roll_deg: 0.0
  # yaw about the body z axis [deg, -180 .. 180]
  yaw_deg: 0.0

# the autopilot link
fcu:
  # UART wired to the autopilot's TELEM port (MAVLink 2)
  port: /dev/ttyAMA0
  # a standard rate (57600, 115200, 921600, ...) [bit/s, 9600 .. 2000000]
  baud: 921600
  # the autopilot's system id; 0: adopt the first autopilot HEARTBEAT on this link, then never
  # switch [0 .. 255]
  system_id: 0
  # telemetry only, never a setpoint (also --dry-run)
  dry_run: false
  # may request OFFBOARD (PX4) / GUIDED (ArduPilot)
  allow_mode_switch: false
  # may arm
  allow_arm: false
  # when following stops in OFFBOARD/GUIDED, switch to (with allow_mode_switch): none | loiter
  # (AUTO.LOITER, LOITER) | position (POSCTL, POSHOLD) | altitude (ALTCTL, ALT_HOLD); until then the
  # hold setpoint streams
  on_stop_mode: loiter
  # stamp telemetry with the autopilot's own sample times mapped onto the companion clock
  # (hal/mavlink/fcu_clock_sync.h), not the time the bytes were read
  time_sync: true
  # .tlog telemetry log path (QGroundControl and MAVProxy read it): each run writes
  # DIR/NAME-YYYYMMDD-HHMMSS.tlog; empty: off
  tlog: ""

# the ground station: UDP link, camera component, who may command, MAVLink 2 signing
gcs:
  # "HOST:PORT" of a ground station over UDP (QGroundControl: port 14550), accepted only from it;
  # empty: the FCU's UART only
  udp: ""
  # MAVLink component id of Kestrel's camera (QGroundControl's tracking UI) [100 .. 105]
  camera_component_id: 100
  # file the parameters set over MAVLink (PARAM_SET) are kept in; empty: not kept
  params_file: ""
  # .tlog rotation size [MiB, 1 .. 4096]
  tlog_max_mib: 64
  # system ids whose commands are obeyed; []: the pinned autopilot's and 255 [1 .. 255]
  allowed_sysids: []
  # obey commands addressed to every system (target_system 0)
  allow_broadcast: false
  # MAVLink 2 signing key file (mode 0600: 64 hex digits or a passphrase); empty: no signing
  signing_key: ""
  # with a key: refuse unsigned frames (RADIO_STATUS exempt)
  require_signing: true
  # link id written into Kestrel's signatures [0 .. 255]
  signing_link_id: 0

# height above ground (hardware)
rangefinder:
  # fcu: DISTANCE_SENSOR (downward) from the autopilot | tfmini: a serial TFmini
  source: fcu
  # tfmini: serial port
  port: /dev/ttyS0
  # tfmini: a standard rate [bit/s, 9600 .. 2000000]
  baud: 115200

# the following controller (algo/control/follow_params.h)
control:
  # setpoint kind: acceleration (SET_POSITION_TARGET_LOCAL_NED type_mask 3135) | velocity (1479)
  output: acceleration
  # line-of-sight rate in eq. (14): track (the tracker's velocity, as the paper) | finite_diff (the
  # target-velocity observer on the relative position)
  los_rate: finite_diff
  # eq. (15) gain (the range the closed-loop test verifies) [1/s, 0.8 .. 3]
  k1: 1.5
  # eq. (15) gain [1/s, 0.8 .. 3]
  k2: 1.5
  # desired line of sight [x, y] in the virtual image plane ([0, -1]: the target one height ahead)
  # [-5 .. 5]
  eps_d: [0.0, -1.0]
  # horizontal acceleration limit [m/s^2, 0.1 .. 20]
  accel_max_mps2: 3.0
  # horizontal velocity limit [m/s, 0.1 .. 30]
  vel_max_mps: 8.0
  # limit of the closing-speed demand h k1 k2/(k1+k2) |eps - eps_d| (no overshoot when saturated)
  # [m/s, 0.1 .. 30]
  closing_speed_max_mps: 3.0
  # feedforward of the desired line of sight turning with the vehicle's yaw (0: eq. (15) as printed,
  # 1: exact) [0 .. 1]
  eps_d_rotation_ff: 0.85
  # finite_diff: low-pass time constant of the target-velocity estimate the heading law uses (and
  # the lowpass observer) [s, 0.01 .. 5]
  fd_tau_s: 0.5
  # finite_diff: the observer's start: difference (first one-frame difference) | track (the
  # tracker's velocity) | vehicle (zero relative velocity) | measurement (the measurement's own flow
  # velocity, else track)
  fd_seed: measurement
  # finite_diff: the observer: lowpass (first-order low-pass of the one-frame difference) |
  # alpha_beta (second-order filter of the relative position)
  fd_filter: alpha_beta
  # alpha_beta: natural frequency (a target accelerating at a lags by 2 zeta a / omega) [rad/s, 0.1
  # .. 20]
  fd_omega_rps: 3.0
  # alpha_beta: damping [0.1 .. 3]
  fd_zeta: 0.7
  # finite_diff: the measurement's own velocity (its features' mean compensated flow) corrects the
  # observer by dt / (tau + dt) per frame; 0: off [s, 0 .. 10]
  fd_meas_vel_tau_s: 0.1
  # below this height the position law holds [m, 0.1 .. 100]
  height_min_m: 1.0
  # height hold above ground (rangefinder) [m, 0.5 .. 120]
  height_sp_m: 10.0
  # rangefinder readings beyond this are invalid [m, 1 .. 500]
  range_max_m: 40.0
  # the rangefinder reports the slant range along body z (DISTANCE_SENSOR, TFmini): multiply by
  # cos(roll) cos(pitch)
  range_tilt_compensate: true
  # yaw-rate limit (also the slew rate of the yaw setpoint) [rad/s, 0.05 .. 6]
  yaw_rate_max_rps: 0.3
  # yaw-rate command per rad of heading error (eqs. 16-19) [1/s, 0.05 .. 20]
  k_yaw: 0.8
  # hold the heading (yaw rate 0) while the followed target coasts
  yaw_hold_coasting: true
  # align the heading with the target's course above this ground speed [m/s, 0 .. 20]
  heading_speed_on_mps: 0.7
  # ... and hold the last desired yaw below this (hysteresis) [m/s, 0 .. 20]
  heading_speed_off_mps: 0.5
  # acquire without a target this long: hold [s, 0.1 .. 3600]
  acquire_timeout_s: 10.0
  # lost this long: hold [s, 0.1 .. 3600]
  lost_timeout_s: 6.0
  # keep following a coasting (predicted, unmeasured) target this long before lost [s, 0 .. 5]
  coast_s: 0.7
  # after a target loss (target faults only) fly on at its last ground velocity this long, then
  # hold; 0: hold at once [s, 0 .. 30]
  lost_continue_s: 3.0
  # ... only after following the same target this long [s, 0 .. 60]
  lost_continue_after_s: 4.0
  # ... the velocity decaying as exp(-t / decay); 0: constant [s, 0 .. 60]
  lost_continue_decay_s: 6.0
  # ... the velocity low-passed with this time constant, flown only if the estimate stayed within
  # lost_continue_tol_mps of it that long [s, 0 .. 10]
  lost_continue_tau_s: 1.0
  # ... that tolerance [m/s, 0.01 .. 20]
  lost_continue_tol_mps: 1.5
  # older attitude: hold [s, 0.01 .. 5]
  attitude_max_age_s: 0.1
  # no accepted rangefinder reading this long: hold [s, 0.01 .. 5]
  height_max_age_s: 0.3
  # older track list: hold [s, 0.01 .. 5]
  target_max_age_s: 0.25
  # follow as soon as a target is selected (else: ground command MAV_CMD_USER_1 or a camera track
  # command)
  auto_engage: false

# which track is followed (algo/select)
selection:
  # center (the track closest to the image centre) | user (the ID a ground command names,
  # MAV_CMD_USER_3)
  policy: center
  # re-acquire a lost target by its colour profile
  reid: true
  # steps a new candidate must be the best before it is locked [1 .. 100]
  confirm_frames: 3
  # Bhattacharyya coefficient needed to re-acquire [0 .. 1]
  reid_min_score: 0.7
  # lost longer: forget the profile [s, 0.1 .. 3600]
  reid_timeout_s: 10.0
  # keep the lock on a coasting track (same ID) while its last measurement is this recent [s, 0 ..
  # 10]
  coast_max_s: 1.0

# the R-RANSAC multiple-target tracker (algo/mtt/tracker_params.h)
tracker:
  # N: scans kept for RANSAC initialisation [2 .. 32]
  window_scans: 15
  # M: track bank size [1 .. 16]
  max_tracks: 10
  # q: spectral density of the white-noise acceleration, normalized image units [1/s^3, 1e-06 ..
  # 100]
  process_noise: 0.005
  # adaptive process noise (turning targets): a track's q is scaled by clamp((NIS / 2)^2, 1, this),
  # NIS its last update's [1 .. 1000000]
  maneuver_max_q_scale: 100.0
  # hypotheses per initialisation attempt [1 .. 1000]
  ransac_iterations: 40
  # window scans with an inlier a new track needs [2 .. 32]
  min_init_score: 7
  # RANSAC stops at a hypothesis with this score [2 .. 32]
  early_stop_score: 12
  # a hypothesis' inliers are gated on this times the measurement covariance [0.1 .. 100]
  init_cov_scale: 2.0
  # the final inliers must fit one trajectory with at most this chi2 per degree of freedom [0.1 ..
  # 1000]
  init_max_chi2_per_dof: 2.5
  # fastest plausible target, normalized image units per second [1/s, 0.001 .. 100]
  max_speed: 0.5
  # chi2(2) association gate [0.5 .. 1000]
  gate: 11.8
  # a measurement narrower than its track's extent is partial: this times the missing width^2
  # (height^2) is added to its variance; 0: off [0 .. 1000]
  partial_var_scale: 10.0
  # the track extent shrinks towards a smaller box by this per update [0.0001 .. 1]
  extent_shrink_alpha: 0.02
  # a new track's velocity is updated with its measurement's own (the features' mean flow) at this
  # variance; 0: off [1/s^2, 0 .. 1]
  birth_meas_vel_var: 4e-04
  # a track without a measurement this long is removed [s, 0.05 .. 60]
  track_timeout_s: 1.0
  # window scans with an inlier per scan alive for a good track [0 .. 1]
  good_inlier_ratio: 0.75
  # an ID'd track stays good above this ratio [0 .. 1]
  keep_inlier_ratio: 0.35
  # a track is good only after this lifetime [s, 0 .. 60]
  good_min_age_s: 0.2
  # a track without a measurement for longer is not good [s, 0 .. 60]
  good_max_coast_s: 0.15

# KLT features, homography and essential matrix, moving/static segmentation, measurements
# (algo/frontend)
frontend:
  # KLT features kept alive [16 .. 2048]
  features: 500
  # replenish grid columns (each cell gets an even share) [1 .. 64]
  grid_cols: 16
  # replenish grid rows [1 .. 64]
  grid_rows: 12
  # Lucas-Kanade window side, odd [px, 5 .. 31]
  lk_window: 11
  # pyramid levels including full resolution [1 .. 6]
  pyramid_levels: 4
  # forward-backward error limit [px, 0.05 .. 10]
  fb_threshold_px: 0.5
  # forward-backward check in full only where a track disagrees with its neighbours' median flow by
  # more than this (others on the finest level); 0: always full [px, 0 .. 10]
  fb_gate_px: 0.5
  # empty grid cells searched per frame once the feature target is reached; 0: off [0 .. 4096]
  refresh_cells: 2
  # paper (homography and epipolar tests) | parallax (plane + parallax: keeps targets moving along
  # epipolar lines)
  classifier: parallax
  # the paper's eta1 (homography transfer threshold) = max(eta1_min_px, this x sigma_r), sigma_r the
  # frame's residual noise of the homography's inliers [1 .. 20]
  eta1_sigmas: 3.7
  # floor of eta1 [px, 0.05 .. 20]
  eta1_min_px: 0.5
  # the paper's eta2 (epipolar Sampson threshold) [px, 0.1 .. 50]
  eta2_px: 1.0
  # floor of the parallax test's per-point noise (sigma_r / sqrt 2) [px, 0.01 .. 10]
  noise_min_px: 0.2
  # RANSAC inlier threshold of the frame homography [px, 0.1 .. 50]
  homography_threshold_px: 1.5
  # parallax: tallest static structure expected [m, 0 .. 500]
  max_structure_height_m: 15.0
  # link distance between moving features of one target [px, 1 .. 500]
  cluster_radius_px: 30.0
  # moving features up to this far apart join one target when their compensated flows agree within
  # cluster_flow_tol_px; 0: off [px, 0 .. 500]
  cluster_far_px: 60.0
  # ... that agreement, per frame [px, 0.01 .. 50]
  cluster_flow_tol_px: 0.7
  # a measurement's position: 0 its features' centroid (the paper), 1 the midpoint of their extent
  # [0 .. 1]
  cluster_box_weight: 1.0
  # moving features a measurement needs [1 .. 1000]
  min_cluster_size: 3
  # estimate the essential matrix (the paper's epipolar test; the parallax classifier's rotation)
  use_essential: true

# a followed target that stops (algo/stationary)
stationary:
  # hold a followed target that stops where its own KLT features (noted while it moved) still are
  enabled: true
  # no measurement this long before the first decision [s, 0.01 .. 10]
  min_gap_s: 0.2
  # noted features still tracked that a hold needs [1 .. 64]
  min_members: 6
  # part of the noted features still tracked [0.01 .. 1]
  alive_frac: 0.7
  # features within the track box grown by this part of its size [0 .. 10]
  box_margin: 0.25
  # not held if last measured faster than this, normalized units per second (a stopping target slows
  # first) [1/s, 0.001 .. 100]
  max_speed: 0.09
  # longest hold of one stop [s, 0.1 .. 3600]
  max_hold_s: 30.0

# the designated target's appearance model (algo/target)
target:
  # the designated target (a ground-station box or point) gets an appearance model: a template
  # (colour from a BGR frame, else grey) matched by normalized cross-correlation where its track
  # predicts it
  enabled: true
  # NCC that keeps the target [-0.99 .. 0.99]
  min_score: 0.45
  # NCC that re-finds it once lost [-0.99 .. 0.99]
  reacquire_score: 0.7
  # template longer side at the model scale (cost grows with its square) [px, 4 .. 24]
  template_px: 24
  # template blending weight per frame while it matches [0 .. 1]
  learn_rate: 0.1
  # measurement standard deviation of a perfect match [px, 0.01 .. 100]
  sigma_px: 1.5
  # lost this long: the designation ends [s, 0 .. 3600]
  lost_timeout_s: 20.0

# scheduling of the process
realtime:
  # 1..99: SCHED_FIFO (needs CAP_SYS_NICE); 0: normal scheduling [0 .. 99]
  fifo_priority: 0
  # mlockall (needs CAP_IPC_LOCK)
  lock_memory: false
  # pin to this CPU; -1: any [-1 .. 1023]
  cpu: -1

# the flight recorder (hal/flightlog)
recorder:
  # flight recorder: every HAL input and the key outputs into DIR/PREFIX_NNNNNN.klog (kestrel-replay
  # --log replays it; also kestrel --record DIR)
  enabled: false
  # folder of the flight logs
  dir: flightlog
  # file name prefix (1..60 characters, no '/')
  prefix: flight
  # rotation: a new file beyond this size [MiB, 1 .. 4096]
  max_file_mib: 64
  # files kept (the oldest are deleted) [1 .. 100000]
  max_files: 8
  # producer -> writer ring, a power of two, allocated at init [MiB, 1 .. 1024]
  ring_mib: 16
  # store every Nth frame (1: all, needed for an exact replay; 0: none) [0 .. 1000]
  frame_decimation: 1
  # store chroma too (forced on when selection.reid is on, for an exact replay)
  frame_colour: false
  # fdatasync after each flush: flushed records survive power loss
  sync: true
  # bytes the writer writes per flush [KiB, 16 .. 65536]
  flush_kib: 1024
  # without sync: time per flush (checked every 128 KiB); 0: bytes only [us, 0 .. 100000]
  flush_us: 800
