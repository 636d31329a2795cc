// VisionPipeline: one frame's way through the algo stages (README "One frame's way"):
//   grey frame k, t_k, context -> Frontend::process -> FrameMotion + MeasurementScan
//                              -> mtt::Tracker::step -> TrackList
//                              -> StationaryCheck (the followed track: stopped? then held)
//                              -> TrackSelector::step (policy, hysteresis, re-identification)
// The designated target (algo/target) measures its track by appearance before the tracker step
// and turns designations (box, point, ID) into the selector's command after it.
// Control is a separate stage the Application runs on the selection (kestrel-replay stops here). Everything is owned by value and sized at compile time: construct once at
// init (statically or with one new at start-up; about 0.5 MB), then process() never allocates.
// A frame the front end cannot use still steps the tracker (tracks coast) so a bad frame never
// freezes the track list; the statuses of both stages are reported.
#pragma once
#include <array>
#include <cstdint>

#include <opencv2/core.hpp>

#include "algo/camera/camera_model.h"
#include "algo/frontend/frontend.h"
#include "algo/mtt/tracker.h"
#include "algo/select/track_selector.h"
#include "algo/stationary/stationary_check.h"
#include "algo/target/designated_target.h"
#include "algo/types/types.h"

namespace kestrel::app {

struct VisionParams {
  algo::FrontendParams frontend{};
  algo::mtt::TrackerParams tracker{};
  algo::SelectParams select{};
  algo::StationaryParams stationary{};
  algo::target::TargetParams target{};
};

struct VisionOutput {
  algo::FrontendStatus frontend_status = algo::FrontendStatus::kNotInitialized;
  algo::mtt::Status tracker_status = algo::mtt::Status::kOk;
  algo::FrameMotion motion{};
  algo::MeasurementScan scan{};
  algo::TrackList tracks{};
  algo::Selection selection{};
  algo::StationaryResult stationary{};  // the check of the followed track (its status: why)
  std::int64_t frontend_ns = 0;  // wall time of each stage when a profiling clock is given
  std::int64_t tracker_ns = 0;
  std::int64_t select_ns = 0;
  std::int64_t target_ns = 0;  // the designated target's model (inside tracker_ns and select_ns)
  algo::target::TargetStatus target{};
};

class VisionPipeline {
 public:
  explicit VisionPipeline(const VisionParams& p);
  VisionPipeline(const VisionPipeline&) = delete;
  VisionPipeline& operator=(const VisionPipeline&) = delete;

  // false + a reason when the camera or the parameters are unusable.
  bool init(const algo::CameraIntrinsics& k, const char** why);
  // grey: CV_8UC1 view of the frame (not owned, not copied); appearance: the same frame in
  // BGR (CV_8UC3) or grey for re-identification, or nullptr. now_ns: optional profiling clock.
  const VisionOutput& process(const cv::Mat& grey, std::int64_t t_ns, const algo::FrontendContext& ctx,
                              const cv::Mat* appearance = nullptr, const algo::SelectCommand& cmd = {},
                              algo::FrontendDebug* debug = nullptr, std::int64_t (*now_ns)() = nullptr);
  const VisionOutput& output() const { return out_; }
  const algo::CameraModel& camera() const { return cam_; }
  const algo::Frontend& frontend() const { return frontend_; }
  const algo::mtt::Tracker& tracker() const { return tracker_; }
  const algo::TrackSelector& selector() const { return selector_; }
  const algo::target::DesignatedTarget& target() const { return target_; }
  void reset();

 private:
  VisionParams p_;
  algo::CameraModel cam_;
  algo::Frontend frontend_;
  algo::mtt::Tracker tracker_;
  algo::StationaryCheck stationary_;
  algo::FeatureObsList features_;  // the front end's features of this frame (for the check)
  // The check's density request for the next frame (the front end's input).
  Eigen::Vector2f density_at_ = Eigen::Vector2f::Zero();
  bool density_ = false;
  algo::TrackSelector selector_;
  algo::target::DesignatedTarget target_;
  VisionOutput out_;
  bool ready_ = false;
  std::int64_t last_scan_t_ns_ = 0;
};

}  // namespace kestrel::app
