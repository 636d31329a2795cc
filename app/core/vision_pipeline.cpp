#include "app/core/vision_pipeline.h"

namespace kestrel::app {

VisionPipeline::VisionPipeline(const VisionParams& p) : p_(p), tracker_(p.tracker) {}

bool VisionPipeline::init(const algo::CameraIntrinsics& k, const char** why) {
  ready_ = false;
  if (cam_.init(k) != algo::CameraStatus::kOk) {
    if (why) *why = "camera intrinsics are invalid (size, focal length or distortion not finite/positive)";
    return false;
  }
  algo::FrontendParams fp = p_.frontend;
  fp.features.width = k.width;
  fp.features.height = k.height;
  const algo::FrontendStatus s = frontend_.init(fp, cam_);
  if (s != algo::FrontendStatus::kOk) {
    if (why) *why = algo::to_string(s);
    return false;
  }
  algo::SelectParams sp = p_.select;
  sp.appearance.fx = static_cast<float>(k.fx);
  sp.appearance.fy = static_cast<float>(k.fy);
  sp.appearance.cx = static_cast<float>(k.cx);
  sp.appearance.cy = static_cast<float>(k.cy);
  if (selector_.init(sp) != algo::SelectStatus::kOk) {
    if (why) *why = "track selection parameters are invalid";
    return false;
  }
  if (!target_.init(p_.target, cam_)) {
    if (why) *why = "target model parameters are invalid";
    return false;
  }
  if (!stationary_.init(p_.stationary)) {
    if (why) *why = "stationary-target check parameters are invalid";
    return false;
  }
  tracker_.reset();
  out_ = VisionOutput{};
  last_scan_t_ns_ = 0;
  ready_ = true;
  return true;
}

void VisionPipeline::reset() {
  frontend_.reset();
  tracker_.reset();
  stationary_.reset();
  density_ = false;
  target_.reset();
  out_ = VisionOutput{};
  last_scan_t_ns_ = 0;
}

const VisionOutput& VisionPipeline::process(const cv::Mat& grey, std::int64_t t_ns, const algo::FrontendContext& ctx,
                                            const cv::Mat* appearance, const algo::SelectCommand& cmd,
                                            algo::FrontendDebug* debug, std::int64_t (*now_ns)()) {
  if (!ready_) {
    out_.frontend_status = algo::FrontendStatus::kNotInitialized;
    return out_;
  }
  const std::int64_t t0 = now_ns ? now_ns() : 0;
  algo::FrontendContext fctx = ctx;
  fctx.keep_density = density_;
  fctx.keep_density_at = density_at_;
  density_ = false;
  features_.clear();
  out_.frontend_status =
      frontend_.process(grey, t_ns, fctx, out_.motion, out_.scan, debug, stationary_.enabled() ? &features_ : nullptr);
  const std::int64_t t1 = now_ns ? now_ns() : 0;
  std::int64_t target_ns = 0;
  // The target model matches in colour when the frame comes in colour too.
  const bool colour = appearance != nullptr && appearance->type() == CV_8UC3 && appearance->size() == grey.size();
  const cv::Mat& target_img = colour ? *appearance : grey;
  // The tracker needs strictly increasing scan times. A frame rejected for its time (or
  // before the first good frame) does not step it; any other failure steps it with an empty
  // scan and an invalid motion so the tracks coast.
  if (out_.frontend_status != algo::FrontendStatus::kBadTime && t_ns > last_scan_t_ns_) {
    out_.scan.t_ns = t_ns;
    out_.motion.t_ns = t_ns;
    const std::int64_t ta = now_ns ? now_ns() : 0;
    const algo::Measurement* dm = target_.measure(target_img, out_.motion, out_.tracks, t_ns);
    target_ns += (now_ns ? now_ns() : 0) - ta;
    out_.tracker_status = tracker_.step(out_.scan, out_.motion, out_.tracks, dm);
    last_scan_t_ns_ = t_ns;
    // The followed track (last frame's selection): a stopped target is held where it stands.
    // (Disabled, the check returns kOff at once: the front end does not list its features.)
    const bool labelled = out_.frontend_status == algo::FrontendStatus::kOk;
    out_.stationary = stationary_.step(std::span<const algo::FeatureObs>(features_.data(), features_.size()), labelled,
                                       out_.tracks, out_.selection.selected_id, t_ns);
    if (out_.stationary.status == algo::StationaryStatus::kStopped)
      (void)tracker_.hold_stationary(out_.stationary.id, out_.stationary.pos, out_.tracks);
    // While its check waits or holds, the target keeps the feature density it had while moving
    // (the feature tracker prunes the extra corners of a cell that stops being boosted, and a
    // stopped car loses most of its noted features within a few frames): a request for the
    // next frame. Around a target that went under trees the extra corners can make clusters of
    // canopy parallax.
    if (out_.stationary.status == algo::StationaryStatus::kWaiting || out_.stationary.status == algo::StationaryStatus::kStopped)
      for (const auto& t : out_.tracks.tracks)
        if (t.id == out_.stationary.id) {
          density_at_ = t.pos;
          density_ = true;
        }
  }
  const std::int64_t t2 = now_ns ? now_ns() : 0;
  const algo::SelectCommand sel_cmd = target_.after_step(target_img, tracker_, out_.tracks, cmd, out_.tracks.t_ns);
  out_.target = target_.status();
  target_ns += (now_ns ? now_ns() : 0) - t2;
  out_.selection = selector_.step(out_.tracks, appearance, sel_cmd, out_.tracks.t_ns);
  const std::int64_t t3 = now_ns ? now_ns() : 0;
  out_.frontend_ns = t1 - t0;
  out_.tracker_ns = t2 - t1;
  out_.select_ns = t3 - t2;
  out_.target_ns = target_ns;
  return out_;
}

}  // namespace kestrel::app
