// kestrel-replay --log: re-runs the Application on a flight log (issue 8 item 3).
//
// The log's kAppConfig record (app/core/app_recorder.h) rebuilds the recorded run's
// configuration (camera intrinsics included, no calibration file needed), the executive's t0
// and which HAL devices were bound; the Application then runs its own task table on the replay
// HAL fakes (hal/flightlog/replay_hal.h) in virtual time, so each task consumes the inputs the
// live task consumed. Its key outputs (kAppVision / kAppSetpoint records, FCU bytes)
// are compared byte for byte with the ones the live run recorded.
// Exactness: the log holds every clock read of the live loop (kAppClock); the replay clock
// returns them in order, so the executive runs and skips the same frames and the tasks see the
// same times as on the board or in the sim; with the same build and undecimated frames the
// outputs are bit-identical. Inputs are applied between the clock reads they were logged
// between: the devices' records and the app's own inputs (kAppRequest: engage()/disengage()
// requests, made again on the replayed Application). A log without clock reads falls back to time quantized to minor frames (exact only
// for virtual-time recordings). Any difference is reported as the first differing output.
// Outputs in out_dir (deterministic: two replays of one log are byte-identical):
//   setpoints.csv  one line per control step (t_ns, state, mode, reason, target, accel, vel, yaw)
//   tracks.txt     MOTChallenge lines for good tracks (vision frame, id, box in pixels, conf)
//   summary.json   records read/skipped, frames, outputs recorded/replayed/identical, FCU bytes
// A torn or corrupt log replays what is intact (message in `warnings`); it fails (non-zero)
// only when nothing is readable (no file, not a log, no configuration record).
#pragma once
#include <cstdint>
#include <string>

namespace kestrel::app::replay {

struct LogReplayOptions {
  std::string log;      // a .klog file or a directory of rotated files
  std::string out_dir;
};

struct LogReplayResult {
  std::uint64_t records_ok = 0, records_corrupt = 0, torn_tails = 0, skipped_bytes = 0;
  std::uint64_t frames_in_log = 0, frames_missing = 0;  // frames_missing: decimated (not stored)
  std::uint64_t frames_processed = 0, minor_frames = 0, frames_skipped = 0;
  bool exact_clock = false;  // the log holds the live clock reads (replayed in order)
  std::uint64_t recorder_dropped = 0;  // records the live recorder dropped (ring full), as logged
  std::uint64_t outputs_recorded = 0, outputs_replayed = 0, outputs_identical = 0;
  std::int64_t first_mismatch = -1;  // index of the first recorded output that differs
  std::string mismatch_detail;       // what differs there (types, times, first differing byte)
  bool outputs_match = false;        // every recorded output identical (and none missing)
  std::uint64_t fcu_tx_recorded = 0, fcu_tx_replayed = 0;
  bool fcu_tx_match = false;         // the replayed FCU bytes equal the recorded ones (prefix if torn)
  std::uint64_t gcs_tx_recorded = 0, gcs_tx_replayed = 0;
  bool gcs_tx_match = false;         // the same for the ground station's link (gcs.udp)
  std::uint64_t setpoints = 0, track_lines = 0;
  std::string warnings;              // torn / corrupt / decimated / build notes, one per line
  std::string setpoints_path, tracks_path, summary_path;
};

// 0 ok (also for a damaged log that replayed its intact part), 1 input error (nothing
// readable), 3 output error. err: the message for a non-zero return.
int run_log_replay(const LogReplayOptions& o, LogReplayResult& r, std::string& err);

}  // namespace kestrel::app::replay

// kestrel-replay's --log entry point (prints the result; main_replay.cpp).
int kestrel_replay_log_main(const std::string& log, const std::string& out, std::string& err);
