%YAML:1.0
---
# Kestrel configuration. Every key is optional; the value shown is the default.
# Comments must stand on their own lines (OpenCV's YAML reader keeps a trailing '# ...' as part
# of a plain value).
# Check a file without flying:  kestrel --config kestrel.yaml --check-config
camera:
  # v4l2 | y4m (a YUV4MPEG2 file played as the camera, bench tests)
  source: v4l2
  # V4L2 device, or the .y4m path
  device: /dev/video0
  width: 640
  height: 480
  fps: 30
  # GREY | YUYV | NV12 (the Y plane is used; chroma for re-identification)
  pixel_format: YUYV
  # OpenCV calibration YAML (camera_matrix, distortion_coefficients, image_width,
  # image_height); empty: pinhole from hfov_deg
  calibration: ""
  hfov_deg: 70
mount:
  # camera looking forward, pitched down from the body x axis
  pitch_down_deg: 45
  roll_deg: 0
  yaw_deg: 0
fcu:
  # UART wired to the autopilot's TELEM port (MAVLink 2)
  port: /dev/ttyAMA0
  baud: 921600
  # 0: adopt the autopilot's system id
  system_id: 0
  # true: telemetry only, never a setpoint (also --dry-run)
  dry_run: false
  # may request OFFBOARD (PX4) / GUIDED (ArduPilot)
  allow_mode_switch: false
  # may arm
  allow_arm: false
  # when following stops in OFFBOARD/GUIDED, switch to (with allow_mode_switch):
  # none | loiter (PX4 AUTO.LOITER, Copter LOITER) | position (POSCTL, POSHOLD) | altitude
  # (ALTCTL, ALT_HOLD); until then the hold setpoint keeps streaming
  on_stop_mode: loiter
  # stamp attitude/IMU/position/range with the autopilot's own sample times (time_boot_ms,
  # time_usec) mapped onto the companion clock through the least-delay offset, instead of the
  # time the bytes were read (UART + polling delay, 3-11 ms; see hal/mavlink/fcu_clock_sync.h)
  time_sync: true
  # .tlog telemetry log (QGroundControl / MAVProxy read it), Unix-epoch stamps; each run
  # writes a new DIR/NAME-YYYYMMDD-HHMMSS.tlog (UTC), rotated at gcs.tlog_max_mib; "" = off
  tlog: ""
gcs:
  # "HOST:PORT" of a ground station over UDP, quoted (e.g. "192.168.1.10:14550" for
  # QGroundControl); Kestrel sends to it and accepts only from it; empty: the FCU's UART only
  udp: ""
  # MAVLink component id of Kestrel's camera (100..105; QGroundControl's tracking UI)
  camera_component_id: 100
  # file the parameters set over MAVLink (PARAM_SET) are kept in; empty: not kept
  params_file: ""
  # .tlog rotation: a new file when the current one reaches this size
  tlog_max_mib: 64
  # system ids whose commands are obeyed; [] = the pinned autopilot's system id and 255
  allowed_sysids: []
  # obey commands addressed to every system (target_system 0)
  allow_broadcast: false
  # MAVLink 2 signing key file (mode 0600: 64 hex digits or a passphrase); "" = no signing
  signing_key: ""
  # with a key: refuse unsigned frames (RADIO_STATUS exempt)
  require_signing: true
  # link id written into Kestrel's signatures
  signing_link_id: 0
rangefinder:
  # fcu: DISTANCE_SENSOR (downward) from the autopilot | tfmini: serial TFmini
  source: fcu
  # tfmini only
  port: /dev/ttyS0
  baud: 115200
control:
  # acceleration (SET_POSITION_TARGET_LOCAL_NED type_mask 3135) | velocity (1479)
  output: acceleration
  # follow as soon as a target is selected (else: ground command MAV_CMD_USER_1)
  auto_engage: false
  # line-of-sight rate in eq. (14): track (the tracker's velocity, as the paper) | finite_diff
  # (target-velocity observer on the relative position; kestrel-sim uses it, see
  # app/sim/scenarios/app/kestrel_sim.yaml)
  los_rate: finite_diff
  # eq. (15) gains, 1/s; tested range 0.8 .. 3.0
  k1: 1.5
  k2: 1.5
  # desired line of sight in the virtual image plane (target one height ahead)
  eps_d: [0.0, -1.0]
  accel_max_mps2: 3.0
  vel_max_mps: 8.0
  closing_speed_max_mps: 3.0
  # beyond the paper: scale the horizontal acceleration down so that the tilt it takes does not
  # lift the target above the image's top edge minus view_margin (normalized; the edge comes
  # from the calibration). A body-fixed camera pitches with the vehicle: chasing a target that
  # accelerates away pitches it out of the top of the image (algo/control/view_limit.h). Only
  # the top edge: braking is never limited. Off by default; kestrel-sim fast with a 45-deg
  # camera kept the car in view 13.6 s instead of 4 s, but could not keep up either way
  keep_in_view: false
  view_margin: 0.1
  # beyond the paper: feedforward (0..1) of the desired line of sight turning with the
  # vehicle's yaw (algo/control/follow_params.h); 0: eq. (15) as printed
  eps_d_rotation_ff: 0.85
  # finite_diff los_rate only: low-pass time constant of the target-velocity observer, s
  fd_tau_s: 0.5
  # finite_diff only: the observer's start when following starts: track (the tracker's
  # ground-relative velocity) | vehicle (zero relative velocity) | difference (the first
  # one-frame difference: ~7 m/s of noise at 15 m, 30 Hz) | measurement (the measurement's own
  # flow velocity, see fd_meas_vel_tau_s; track when it has none)
  fd_seed: measurement
  # finite_diff only: hold the estimate while the followed track coasts (a prediction is not
  # a measurement)
  fd_hold_coasting: true
  # finite_diff only: the observer's filter. lowpass: first-order low-pass of the one-frame
  # difference (fd_tau_s). alpha_beta: second-order filter of the relative position, natural
  # frequency fd_omega_rps, damping fd_zeta; its velocity estimate rolls the centroid noise
  # off (tests/control: 2.6x smaller frame-to-frame setpoint steps, 6.7x with fd_filter_position),
  # and a target accelerating at a is followed with a velocity lag of 2 zeta a / omega. The
  # heading law keeps the low-pass estimate (fd_tau_s) in both modes.
  fd_filter: alpha_beta
  fd_omega_rps: 3.0
  fd_zeta: 0.7
  # alpha_beta only: the position law uses the filtered relative position as eps^v
  fd_filter_position: true
  # finite_diff only: the measurement's own velocity (the clusters' mean compensated flow,
  # mapped to the ground) corrects the observer by dt / (tau + dt) per frame, s; 0: off
  fd_meas_vel_tau_s: 0.1
  height_min_m: 1.0
  # height hold above ground (rangefinder)
  height_sp_m: 10.0
  range_max_m: 40.0
  # the rangefinder reports the slant range along the body z axis (PX4/ArduPilot
  # DISTANCE_SENSOR, TFmini): multiply by cos(roll) cos(pitch) for the height
  range_tilt_compensate: true
  yaw_rate_max_rps: 0.3
  k_yaw: 0.8
  # beyond the paper: weight (0..1) of the bearing to the target in the desired yaw (0: align
  # with the target's course, eqs. 16-19), counted beyond a deadband (rad)
  yaw_los_weight: 0.0
  yaw_los_deadband_rad: 0.0
  # align heading with the target's course above this speed
  heading_speed_on_mps: 0.7
  heading_speed_off_mps: 0.5
  acquire_timeout_s: 10.0
  lost_timeout_s: 6.0
  # keep following a coasting (predicted, no measurement) target this long before "lost"
  coast_s: 0.7
  # hold the heading (yaw rate 0) while the followed target coasts, instead of turning on a
  # course estimate the last, thinning measurements may have bent (a car going under a tree)
  yaw_hold_coasting: true
  # beyond the paper: for this long after the target is lost (target faults only; a stale
  # attitude or rangefinder holds at once) fly on at the target's last estimated ground velocity
  # (velocity setpoint, yaw rate 0, no climb), then hold; 0: hold at once. For targets that
  # pass under cover in open terrain; the vehicle flies blind meanwhile
  lost_continue_s: 3.0
  # ... only after following the same target this long (not a track followed for a moment)
  lost_continue_after_s: 4.0
  # ... its velocity decaying as exp(-t / decay) (0: constant); a stopped target is lost like a
  # hidden one, and a constant velocity flies past it
  lost_continue_decay_s: 6.0
  # ... the velocity low-passed with this time constant, and flown only if the estimate stayed
  # within lost_continue_tol_mps of it for that long (else hold): a stopping car's estimate can
  # jump sideways while the vehicle brakes (0: the last estimate, unchecked)
  lost_continue_tau_s: 1.0
  lost_continue_tol_mps: 1.5
  # older attitude: hold
  attitude_max_age_s: 0.1
  # older rangefinder reading: hold
  height_max_age_s: 0.3
  target_max_age_s: 0.25
selection:
  # center (closest to the image centre) | user (ground command MAV_CMD_USER_3)
  policy: center
  # re-acquire a lost target by appearance
  reid: true
  confirm_frames: 3
  reid_min_score: 0.7
  reid_timeout_s: 10.0
  # keep the lock on a coasting track (same ID) while its last measurement is this recent
  coast_max_s: 1.0
tracker:
  window_scans: 15
  max_tracks: 10
  process_noise: 0.005
  # NIS-adaptive process noise for turning targets: EWMA weight of the past NIS (0: off) and
  # the largest q scale
  maneuver_nis_alpha: 0.0
  maneuver_max_q_scale: 100
  ransac_iterations: 40
  min_init_score: 7
  early_stop_score: 12
  # a hypothesis' inliers are gated on init_cov_scale x the measurement covariance; the final
  # inliers must fit one trajectory with at most this chi2 per degree of freedom
  init_cov_scale: 2.0
  init_max_chi2_per_dof: 2.5
  max_speed: 0.5
  gate: 11.8
  # a measurement whose box is narrower than its track's extent (a car half under a tree) is
  # partial: partial_var_scale x the missing width^2 (height^2) is added to its variance
  # (0: off); the extent shrinks towards a smaller box by extent_shrink_alpha per update
  partial_var_scale: 10.0
  extent_shrink_alpha: 0.02
  # a new track's velocity is updated with its measurement's own (the cluster's mean flow) with
  # this variance, (1/s)^2, against R-RANSAC's fit to a few jumping positions (0: off)
  birth_meas_vel_var: 0.0004
  track_timeout_s: 1.0
  good_inlier_ratio: 0.75
  keep_inlier_ratio: 0.35
  good_min_age_s: 0.2
  good_max_coast_s: 0.15
  # gnn | pda
  association: gnn
  # constant_velocity | constant_acceleration
  model: constant_velocity
stationary:
  # A followed target that stops gives no moving-feature measurement; it is held where its own
  # KLT features (noted while it moved, by ID) still are: at least min_members of them and
  # alive_frac of the set still tracked, none labelled moving, after min_gap_s without a
  # measurement. Occluded or out of view it loses them and coasts as before (algo/stationary).
  enabled: true
  min_gap_s: 0.2
  min_members: 6
  alive_frac: 0.5
  # features within the track's box grown by this part of its size
  box_margin: 0.25
  # not held if it was last measured faster than this (normalized units/s; 3 m/s at 21 m ~ 0.1-0.16):
  # a stopping target slows down first; one that is occluded goes at speed
  max_speed: 0.09
  max_hold_s: 30.0
target:
  # The designated target (a box or point from the ground station, MAV_CMD_CAMERA_TRACK_RECTANGLE /
  # TRACK_POINT): a template (colour from a BGR frame, else grey) matched by normalized
  # cross-correlation where the homography and its track predict it, the appearance measurement
  # of its track (algo/target).
  enabled: true
  # NCC that keeps the target; NCC that re-finds it once lost
  min_score: 0.45
  reacquire_score: 0.7
  # template's longer side, pixels at the model's scale (cost per frame grows with its square)
  template_px: 24
  # template blending weight per frame while it matches
  learn_rate: 0.1
  # measurement standard deviation of a perfect match, pixels
  sigma_px: 1.5
  # lost this long (no match): the designation ends
  lost_timeout_s: 20.0
frontend:
  features: 500
  grid_cols: 16
  grid_rows: 12
  lk_window: 11
  pyramid_levels: 4
  fb_threshold_px: 0.5
  # forward-backward check in full only where a track disagrees with its neighbours' median
  # flow by more than this (px; the others are checked back on the finest level); 0: always full
  fb_gate_px: 0.5
  # empty grid cells searched per frame once the feature target is reached (a target entering
  # or moving again in a poorly covered area gets corners); 0: off
  refresh_cells: 2
  # parallax (plane + parallax, keeps targets moving along epipolar lines) | paper
  classifier: parallax
  # the paper's eta1 (homography transfer threshold) follows the frame's residual noise sigma_r
  # (per-axis transfer residual of the homography's inliers): eta1 = max(eta1_min_px,
  # eta1_sigmas sigma_r)
  eta1_sigmas: 3.7
  eta1_min_px: 0.5
  # the paper's eta2 (epipolar threshold), pixels
  eta2_px: 1.0
  # floor of the parallax test's per-point noise (sigma_r / sqrt 2), pixels
  noise_min_px: 0.2
  homography_threshold_px: 1.5
  max_structure_height_m: 15.0
  # clusters (of moving features) | difference (homography-compensated differencing)
  measurements: clusters
  cluster_radius_px: 30.0
  # moving features up to cluster_far_px apart join one target when their ground-compensated
  # flows agree within cluster_flow_tol_px per frame (0: off); the ends of a slow car move alike
  cluster_far_px: 60.0
  cluster_flow_tol_px: 0.7
  # a measurement's position: 0 the centroid of its moving features (the paper), 1 the midpoint
  # of their extent (a box seen from behind has most features on its near face)
  cluster_box_weight: 1.0
  min_cluster_size: 3
  use_essential: true
  # plane+parallax only: accumulate each feature's parallax over frames (finds slow movers
  # along the epipolar lines); a feature turns moving when its accumulated distance beyond the
  # static interval exceeds multi_view_sigmas (one-sided; 3: 0.13 % for a static point at a bound)
  multi_view: false
  multi_view_sigmas: 3.0
realtime:
  # 1..99: SCHED_FIFO (needs root or CAP_SYS_NICE); 0: normal scheduling
  fifo_priority: 0
  # mlockall (needs root or CAP_IPC_LOCK)
  lock_memory: false
  # pin to this CPU; -1: any
  cpu: -1
recorder:
  # flight recorder: every HAL input (frames, IMU, rangefinder, FCU bytes) and the key outputs
  # (tracks, selection, setpoints) into <dir>/<prefix>_NNNNNN.klog; kestrel-replay --log replays it
  # (also enabled by `kestrel --record DIR`)
  enabled: false
  dir: flightlog
  prefix: flight
  # rotation: new file beyond max_file_mib, at most max_files kept (oldest deleted)
  max_file_mib: 64
  max_files: 8
  # producer -> recorder-task ring, power of two, allocated at init
  ring_mib: 16
  # store every Nth frame (1: all, needed for an exact replay; 0: none)
  frame_decimation: 1
  # store chroma too (forced on when selection.reid is on, for an exact replay)
  frame_colour: false
  # fdatasync after each flush: flushed records survive power loss
  sync: true
  # bytes written per recorder-task run (10 Hz) ...
  flush_kib: 1024
  # ... and, when sync is off, the time per run (checked every 128 KiB; 0: bytes only)
  flush_us: 800
