#include "app/replay/video_replay.h"

#include <algorithm>
#include <chrono>
#include <cstring>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <unistd.h>
#include <vector>

#include "algo/camera/camera_model.h"
#include "app/config/calibration.h"
#include "app/core/app_config.h"
#include "algo/select/designation.h"
#include "app/replay/annotate.h"
#include <opencv2/imgproc.hpp>
#include "app/replay/y4m_file.h"
#include "hal/replay/y4m_camera.h"

namespace kestrel::app::replay {

namespace {

std::int64_t steady_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

struct AttitudeSample {
  std::int64_t t_ns;
  Eigen::Quaternionf q;
};

bool load_attitude_csv(const std::string& path, std::vector<AttitudeSample>& out, std::string& err) {
  std::ifstream f(path);
  if (!f) {
    err = "attitude '" + path + "': cannot open the file";
    return false;
  }
  std::string line;
  int n = 0;
  while (std::getline(f, line)) {
    ++n;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    if (out.empty() && std::any_of(line.begin(), line.end(), [](char c) { return std::isalpha(static_cast<unsigned char>(c)) && c != 'e' && c != 'E'; }))
      continue;  // header
    std::vector<double> v;
    std::stringstream ss(line);
    std::string tok;
    while (std::getline(ss, tok, ',')) {
      char* end = nullptr;
      const double d = std::strtod(tok.c_str(), &end);
      if (end == tok.c_str() || !std::isfinite(d)) {
        err = "attitude '" + path + "' line " + std::to_string(n) + ": '" + tok + "' is not a finite number";
        return false;
      }
      v.push_back(d);
    }
    if (v.size() != 5) {
      err = "attitude '" + path + "' line " + std::to_string(n) + ": expected 5 fields t_s,qw,qx,qy,qz, got " +
            std::to_string(v.size());
      return false;
    }
    Eigen::Quaternionf q(static_cast<float>(v[1]), static_cast<float>(v[2]), static_cast<float>(v[3]),
                         static_cast<float>(v[4]));
    if (q.norm() < 0.5f || q.norm() > 1.5f) {
      err = "attitude '" + path + "' line " + std::to_string(n) + ": quaternion is not of unit length";
      return false;
    }
    q.normalize();
    const auto t = static_cast<std::int64_t>(std::llround(v[0] * 1e9));
    if (!out.empty() && t <= out.back().t_ns) {
      err = "attitude '" + path + "' line " + std::to_string(n) + ": times must increase";
      return false;
    }
    out.push_back({t, q});
  }
  if (out.empty()) {
    err = "attitude '" + path + "': no samples";
    return false;
  }
  return true;
}

// Slerp between the samples around t; invalid outside [first, last].
algo::Attitude attitude_at(const std::vector<AttitudeSample>& a, std::int64_t t) {
  algo::Attitude out;
  if (a.empty() || t < a.front().t_ns || t > a.back().t_ns) return out;
  auto it = std::lower_bound(a.begin(), a.end(), t, [](const AttitudeSample& s, std::int64_t x) { return s.t_ns < x; });
  if (it == a.begin()) {
    out.q_nb = it->q;
  } else {
    const AttitudeSample& s1 = *it;
    const AttitudeSample& s0 = *(it - 1);
    const float w = static_cast<float>(static_cast<double>(t - s0.t_ns) / static_cast<double>(s1.t_ns - s0.t_ns));
    out.q_nb = s0.q.slerp(w, s1.q);
  }
  out.t_ns = t;
  out.valid = true;
  return out;
}

struct Stat {
  std::vector<double> v;
  void add(double x) { v.push_back(x); }
  std::string json() const {
    std::vector<double> s = v;
    std::sort(s.begin(), s.end());
    const auto pick = [&](double q) {
      if (s.empty()) return 0.0;
      std::size_t i = static_cast<std::size_t>(std::ceil(q * static_cast<double>(s.size())));
      i = i == 0 ? 0 : i - 1;
      return s[std::min(i, s.size() - 1)];
    };
    double mean = 0;
    for (double x : s) mean += x;
    mean = s.empty() ? 0 : mean / static_cast<double>(s.size());
    char b[160];
    std::snprintf(b, sizeof b, "{\"median\": %.4f, \"p99\": %.4f, \"max\": %.4f, \"mean\": %.4f}", pick(0.5), pick(0.99),
                  s.empty() ? 0.0 : s.back(), mean);
    return b;
  }
};

template <typename T>
std::string json_array(const std::vector<T>& v) {
  std::ostringstream s;
  s << "[";
  for (std::size_t i = 0; i < v.size(); ++i) s << (i ? ", " : "") << v[i];
  s << "]";
  return s.str();
}

std::string json_escape(const std::string& in) {
  std::string o;
  for (char c : in) {
    if (c == '"' || c == '\\') {
      o.push_back('\\');
      o.push_back(c);
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", c);
      o += b;
    } else {
      o.push_back(c);
    }
  }
  return o;
}

bool find_on_path(const char* exe) {
  const char* path = std::getenv("PATH");
  if (!path) return false;
  std::stringstream ss(path);
  std::string dir;
  while (std::getline(ss, dir, ':')) {
    if (dir.empty()) continue;
    const std::string p = dir + "/" + exe;
    if (::access(p.c_str(), X_OK) == 0) return true;
  }
  return false;
}

struct PxBox {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
};

// Pixel box of a normalized (undistorted) box: its corners and edge midpoints projected with
// the camera model (distortion bends the edges), then the bounding box.
PxBox to_pixels(const algo::CameraModel& cam, const algo::Box& b) {
  PxBox o{1e18, 1e18, -1e18, -1e18};
  const double xs[3] = {b.x0, 0.5 * (b.x0 + b.x1), b.x1};
  const double ys[3] = {b.y0, 0.5 * (b.y0 + b.y1), b.y1};
  for (double x : xs)
    for (double y : ys) {
      const Eigen::Vector2d p = cam.project({x, y});
      o.x0 = std::min(o.x0, p.x());
      o.y0 = std::min(o.y0, p.y());
      o.x1 = std::max(o.x1, p.x());
      o.y1 = std::max(o.y1, p.y());
    }
  return o;
}

const char* status_name(algo::FrontendStatus s) { return algo::to_string(s); }

}  // namespace

bool video_params(const VideoReplayOptions& o, VisionParams& p, std::string& err) {
  AppConfig cfg;
  apply_mount(cfg);  // the default mount (45 deg down) gives the front end its nominal "down"
  if (!o.config_yaml.empty()) {
    std::vector<std::string> errors;
    if (!load_app_config(o.config_yaml, cfg, errors)) {
      err = "config '" + o.config_yaml + "':";
      for (const auto& e : errors) err += "\n  " + e;
      return false;
    }
  }
  p.frontend = cfg.frontend;
  p.tracker = cfg.tracker;
  p.stationary = cfg.stationary;
  p.target = cfg.target;
  if (o.pyramid_levels > 0) p.frontend.features.pyramid_levels = o.pyramid_levels;
  if (o.lk_window > 0) p.frontend.features.lk_window = o.lk_window;
  if (o.features > 0) p.frontend.features.target_features = o.features;
  if (o.cluster_radius_px > 0) p.frontend.cluster_radius_px = o.cluster_radius_px;
  if (o.max_speed > 0) p.tracker.max_speed = o.max_speed;
  if (o.max_coast_s >= 0) p.tracker.good_max_coast_s = o.max_coast_s;
  return true;
}

// Largest video side accepted (a 4096 x 4096 frame store is 25 MB).
constexpr std::int32_t kMaxVideoDim = 4096;

int run_video_replay(const VideoReplayOptions& o, VideoReplayResult& r, std::string& err) {
  namespace fs = std::filesystem;
  hal::replay::Y4mCamera in;
  in.set_max_size(kMaxVideoDim, kMaxVideoDim);  // checked before the frame store is sized from the header
  if (in.open(o.video.c_str(), 0) != hal::CameraStatus::kOk) {
    err = "video '" + o.video + "': " + in.last_error();
    return 1;
  }
  struct VideoInfo {
    int width, height, fps_num, fps_den;
  };
  const VideoInfo vi{in.header().width, in.header().height, static_cast<int>(in.header().fps_num),
                     static_cast<int>(in.header().fps_den)};
  const double fps = static_cast<double>(vi.fps_num) / vi.fps_den;
  std::vector<std::uint8_t> frame_store(
      hal::FrameBuffer::bytes_for(vi.width, vi.height, hal::ChromaLayout::kI420));
  hal::FrameBuffer fb(frame_store.data(), frame_store.size(), true);

  algo::CameraIntrinsics K;
  std::string camera_text;
  if (!o.calibration.empty()) {
    if (!load_calibration(o.calibration, K, err)) return 1;
    std::string e2;
    if (!check_calibration_size(K, vi.width, vi.height, e2)) {
      err = "calibration '" + o.calibration + "' does not match video '" + o.video + "': " + e2;
      return 1;
    }
    camera_text = "calibration " + o.calibration;
  } else {
    if (!(o.hfov_deg > 1 && o.hfov_deg < 179)) {
      err = "--hfov must be between 1 and 179 degrees";
      return 1;
    }
    K = algo::intrinsics_from_hfov(vi.width, vi.height, o.hfov_deg);
    char b[96];
    std::snprintf(b, sizeof b, "pinhole from hfov %.2f deg (no calibration file)", o.hfov_deg);
    camera_text = b;
  }
  std::vector<AttitudeSample> att;
  if (!o.attitude_csv.empty() && !load_attitude_csv(o.attitude_csv, att, err)) return 1;
  VisionParams params;
  if (!video_params(o, params, err)) return 1;
  params.frontend.now_ns = &steady_now_ns;
  auto pipeline = std::make_unique<VisionPipeline>(params);
  const char* why = "";
  if (!pipeline->init(K, &why)) {
    err = std::string("vision pipeline refused the camera/parameters: ") + why;
    return 1;
  }
  const algo::CameraModel& cam = pipeline->camera();

  std::error_code ec;
  fs::create_directories(o.out_dir, ec);
  if (ec || !fs::is_directory(o.out_dir)) {
    err = "output directory '" + o.out_dir + "': cannot create it (" + ec.message() + ")";
    return 3;
  }
  r.tracks_path = o.out_dir + "/tracks.txt";
  r.summary_path = o.out_dir + "/summary.json";
  r.followed_path = o.out_dir + "/followed.txt";
  r.video_path = o.write_video ? o.out_dir + "/annotated.y4m" : "";
  r.mp4_path.clear();
  // Stale results of an earlier run must not pass for this one's.
  for (const std::string& p : {r.tracks_path, r.followed_path, r.summary_path, o.out_dir + "/annotated.y4m", o.out_dir + "/annotated.mp4"})
    fs::remove(p, ec);
  const std::string tracks_tmp = r.tracks_path + ".partial", video_tmp = r.video_path + ".partial",
                    summary_tmp = r.summary_path + ".partial";
  std::ofstream tracks(tracks_tmp, std::ios::binary);
  if (!tracks) {
    err = "'" + tracks_tmp + "': cannot create the file";
    return 3;
  }
  const std::string followed_tmp = r.followed_path + ".partial";
  std::ofstream followed(followed_tmp, std::ios::binary);
  if (!followed) {
    err = "'" + followed_tmp + "': cannot create the file";
    return 3;
  }
  Y4mWriter vout;
  if (o.write_video && !vout.open(video_tmp, vi.width, vi.height, vi.fps_num, vi.fps_den, err)) return 3;

  const bool progress = o.progress < 0 ? ::isatty(STDERR_FILENO) != 0 : o.progress > 0;
  auto fd = std::make_unique<algo::FrontendDebug>();
  cv::Mat bgr;
  Stat t_target, t_frontend, t_tracker, t_select, t_total, t_track, t_homography, t_essential, t_classify, t_measure;
  std::vector<int> n_features, n_moving, n_meas, n_tracks, n_good, selected, target_state;
  std::vector<double> target_score;
  std::vector<double> residual_px;
  std::map<std::string, int> statuses;
  Y4mFrame fr;
  const std::size_t cw = static_cast<std::size_t>((vi.width + 1) / 2), chh = static_cast<std::size_t>((vi.height + 1) / 2);
  fr.y.resize(static_cast<std::size_t>(vi.width) * static_cast<std::size_t>(vi.height));
  fr.u.resize(cw * chh);
  fr.v.resize(cw * chh);
  int frame = 0;
  std::string read_err;
  bool input_error = false;
  const auto wall0 = steady_now_ns();
  for (;;) {
    if (o.max_frames > 0 && frame >= o.max_frames) break;
    const hal::CameraStatus cs = in.grab(fb, 0);
    if (cs == hal::CameraStatus::kEndOfStream) break;
    if (cs != hal::CameraStatus::kOk) {
      read_err = "video '" + o.video + "': frame " + std::to_string(frame + 1) + ": " + in.last_error();
      input_error = true;
      break;
    }
    ++frame;
    const hal::FrameView& fv = fb.view();
    const std::int64_t t_ns = fv.t_ns;  // k * den / num s from the Y4M frame rate
    for (int row = 0; row < vi.height; ++row)
      std::memcpy(fr.y.data() + static_cast<std::size_t>(row) * static_cast<std::size_t>(vi.width),
                  fv.y + static_cast<std::size_t>(row) * static_cast<std::size_t>(fv.stride), static_cast<std::size_t>(vi.width));
    if (fv.chroma == hal::ChromaLayout::kI420) {
      for (std::size_t row = 0; row < chh; ++row) {
        std::memcpy(fr.u.data() + row * cw, fv.u + row * static_cast<std::size_t>(fv.chroma_stride), cw);
        std::memcpy(fr.v.data() + row * cw, fv.v + row * static_cast<std::size_t>(fv.chroma_stride), cw);
      }
    } else {  // mono source: neutral chroma
      std::memset(fr.u.data(), 128, fr.u.size());
      std::memset(fr.v.data(), 128, fr.v.size());
    }
    algo::FrontendContext ctx;
    ctx.attitude = attitude_at(att, t_ns);
    const cv::Mat grey(vi.height, vi.width, CV_8UC1, fr.y.data());
    const std::int64_t t0 = steady_now_ns();
    fd->features.clear();
    // The selector's appearance profile wants colour: I420 -> BGR (host-side copy).
    {
      cv::Mat i420(vi.height * 3 / 2, vi.width, CV_8UC1);
      const std::size_t luma = fr.y.size(), cpl = fr.u.size();
      if ((vi.width % 2) == 0 && (vi.height % 2) == 0) {
        std::memcpy(i420.data, fr.y.data(), luma);
        std::memcpy(i420.data + luma, fr.u.data(), cpl);
        std::memcpy(i420.data + luma + cpl, fr.v.data(), cpl);
        cv::cvtColor(i420, bgr, cv::COLOR_YUV2BGR_I420);
      } else {
        cv::cvtColor(grey, bgr, cv::COLOR_GRAY2BGR);  // odd sizes: grey appearance only
      }
    }
    algo::SelectCommand cmd;
    if (frame == o.select_frame && o.select_box)
      cmd = algo::designate_box_px(cam, o.select_box_px[0], o.select_box_px[1], o.select_box_px[2], o.select_box_px[3]);
    else if (frame == o.select_frame && o.select_point)
      cmd = algo::designate_point_px(cam, o.select_point_px[0], o.select_point_px[1]);
    const VisionOutput& out = pipeline->process(grey, t_ns, ctx, &bgr, cmd, fd.get(), &steady_now_ns);
    const std::int64_t t2 = steady_now_ns();
    const int sel = out.selection.has_target ? static_cast<int>(out.selection.selected_id) : 0;
    t_frontend.add(1e-6 * static_cast<double>(out.frontend_ns));
    t_tracker.add(1e-6 * static_cast<double>(out.tracker_ns));
    t_select.add(1e-6 * static_cast<double>(out.select_ns));
    t_target.add(1e-6 * static_cast<double>(out.target_ns));
    target_state.push_back(static_cast<int>(out.target.state) * (out.target.measured ? 1 : -1));
    target_score.push_back(std::round(1000.0 * out.target.score) / 1000.0);
    if (out.selection.has_target) {
      const PxBox b = to_pixels(cam, out.selection.target.box);
      char line[200];
      std::snprintf(line, sizeof line, "%d,%u,%.2f,%.2f,%.2f,%.2f,1,-1,-1,-1\n", frame, out.selection.selected_id, b.x0, b.y0,
                    std::max(1.0, b.x1 - b.x0), std::max(1.0, b.y1 - b.y0));
      followed << line;
      ++r.frames_followed;
    }
    t_total.add(1e-6 * static_cast<double>(t2 - t0));
    const algo::FrontendTimings& ft = pipeline->frontend().timings();
    t_track.add(1e-6 * static_cast<double>(ft.track_ns));
    t_homography.add(1e-6 * static_cast<double>(ft.homography_ns));
    t_essential.add(1e-6 * static_cast<double>(ft.essential_ns));
    t_classify.add(1e-6 * static_cast<double>(ft.classify_ns));
    t_measure.add(1e-6 * static_cast<double>(ft.measure_ns));
    ++statuses[status_name(out.frontend_status)];
    n_features.push_back(static_cast<int>(pipeline->frontend().tracker().size()));
    n_moving.push_back(static_cast<int>(fd->n_moving));
    residual_px.push_back(std::round(fd->residual_px * 1000.0) / 1000.0);
    n_meas.push_back(static_cast<int>(out.scan.z.size()));
    n_tracks.push_back(static_cast<int>(out.tracks.tracks.size()));
    int good = 0;
    for (const algo::TrackReport& tr : out.tracks.tracks) {
      if (!tr.good || tr.id == 0) continue;
      ++good;
      const PxBox b = to_pixels(cam, tr.box);
      char line[200];
      std::snprintf(line, sizeof line, "%d,%u,%.2f,%.2f,%.2f,%.2f,%.3f,-1,-1,-1\n", frame, tr.id, b.x0, b.y0,
                    std::max(1.0, b.x1 - b.x0), std::max(1.0, b.y1 - b.y0), tr.inlier_ratio);
      tracks << line;
    }
    n_good.push_back(good);
    selected.push_back(sel);
    if (good > 0) ++r.frames_with_tracks;

    if (o.write_video) {
      I420Painter pa(fr, vi.width, vi.height);
      for (const algo::DebugFeature& f : fd->features) {
        const bool moving = f.label == algo::MotionLabel::kMoving;
        pa.circle(f.cur_px.x(), f.cur_px.y(), 2, moving ? Rgb{255, 40, 40} : Rgb{40, 220, 40}, 1);
        if (moving) pa.line(f.prev_px.x(), f.prev_px.y(), f.cur_px.x(), f.cur_px.y(), Rgb{255, 40, 40}, 1);
      }
      for (const algo::Measurement& m : out.scan.z) {
        const PxBox b = to_pixels(cam, m.box);
        pa.rect(b.x0 - 2, b.y0 - 2, b.x1 + 2, b.y1 + 2, Rgb{0, 220, 255}, 1);
      }
      for (const algo::TrackReport& tr : out.tracks.tracks) {
        const PxBox b = to_pixels(cam, tr.box);
        const bool is_sel = sel != 0 && tr.good && tr.id == static_cast<std::uint32_t>(sel);
        const Rgb c = is_sel ? Rgb{255, 0, 255} : (tr.good ? Rgb{255, 230, 0} : Rgb{150, 150, 150});
        pa.rect(b.x0 - 4, b.y0 - 4, b.x1 + 4, b.y1 + 4, c, is_sel ? 3 : 1);
        if (tr.good) pa.text(b.x0 - 4, b.y0 - 8, (is_sel ? "TARGET " : "") + std::to_string(tr.id), c, 0.45);
      }
      char hud[160];
      std::snprintf(hud, sizeof hud, "frame %d  %s  feat %d  mov %d  meas %d  tracks %d", frame,
                    status_name(out.frontend_status), n_features.back(), n_moving.back(), n_meas.back(), good);
      pa.text(6, 16, hud, Rgb{255, 255, 255}, 0.45);
      if (!vout.write(fr)) {
        err = "'" + video_tmp + "': write failed (disk full?); outputs left as .partial files in " + o.out_dir;
        return 3;
      }
    }
    if (progress) {
      const double el = 1e-9 * static_cast<double>(steady_now_ns() - wall0);
      const int width = 30;
      const int done = o.max_frames > 0 ? width * frame / o.max_frames : 0;
      std::fprintf(stderr, "\r[%-*s] frame %d  %.1f fps  tracks %d ", width, std::string(static_cast<std::size_t>(std::clamp(done, 0, width)), '#').c_str(),
                   frame, el > 0 ? frame / el : 0.0, good);
      std::fflush(stderr);
    }
  }
  if (progress) std::fprintf(stderr, "\n");
  r.frames = frame;
  tracks.flush();
  followed.flush();
  const bool tracks_ok = static_cast<bool>(tracks) && static_cast<bool>(followed);
  tracks.close();
  followed.close();
  const bool video_ok = !o.write_video || vout.close();

  // summary.json
  std::ofstream js(summary_tmp, std::ios::binary);
  js << "{\n"
     << "  \"video\": \"" << json_escape(o.video) << "\",\n"
     << "  \"width\": " << vi.width << ", \"height\": " << vi.height << ",\n"
     << "  \"fps\": " << fps << ",\n"
     << "  \"frames\": " << frame << ",\n"
     << "  \"complete\": " << (input_error ? "false" : "true") << ",\n"
     << "  \"camera\": {\"model\": \"" << json_escape(camera_text) << "\", \"fx\": " << K.fx << ", \"fy\": " << K.fy
     << ", \"cx\": " << K.cx << ", \"cy\": " << K.cy << "},\n"
     << "  \"attitude\": " << (att.empty() ? "null" : "\"" + json_escape(o.attitude_csv) + "\"") << ",\n"
     << "  \"params\": {\"pyramid_levels\": " << params.frontend.features.pyramid_levels
     << ", \"lk_window\": " << params.frontend.features.lk_window
     << ", \"features\": " << params.frontend.features.target_features
     << ", \"cluster_radius_px\": " << params.frontend.cluster_radius_px
     << ", \"tracker_max_speed\": " << params.tracker.max_speed
     << ", \"tracker_max_coast_s\": " << params.tracker.good_max_coast_s
     << ", \"config\": \"" << json_escape(o.config_yaml) << "\"},\n"
     << "  \"timing_ms\": {\n"
     << "    \"total\": " << t_total.json() << ",\n"
     << "    \"frontend\": " << t_frontend.json() << ",\n"
     << "    \"frontend_track\": " << t_track.json() << ",\n"
     << "    \"frontend_homography\": " << t_homography.json() << ",\n"
     << "    \"frontend_essential\": " << t_essential.json() << ",\n"
     << "    \"frontend_classify\": " << t_classify.json() << ",\n"
     << "    \"frontend_measure\": " << t_measure.json() << ",\n"
     << "    \"tracker\": " << t_tracker.json() << ",\n"
     << "    \"selection\": " << t_select.json() << ",\n"
     << "    \"target_model\": " << t_target.json() << "\n"
     << "  },\n"
     << "  \"frontend_status\": {";
  bool first = true;
  for (const auto& kv : statuses) {
    js << (first ? "" : ", ") << "\"" << json_escape(kv.first) << "\": " << kv.second;
    first = false;
  }
  js << "},\n"
     << "  \"frames_with_tracks\": " << r.frames_with_tracks << ",\n"
     << "  \"per_frame\": {\n"
     << "    \"features\": " << json_array(n_features) << ",\n"
     << "    \"moving\": " << json_array(n_moving) << ",\n"
     << "    \"residual_px\": " << json_array(residual_px) << ",\n"
     << "    \"measurements\": " << json_array(n_meas) << ",\n"
     << "    \"tracks\": " << json_array(n_tracks) << ",\n"
     << "    \"good_tracks\": " << json_array(n_good) << ",\n"
     << "    \"selected_id\": " << json_array(selected) << ",\n"
     << "    \"target_state\": " << json_array(target_state) << ",\n"
     << "    \"target_score\": " << json_array(target_score) << "\n"
     << "  }\n"
     << "}\n";
  js.flush();
  const bool summary_ok = static_cast<bool>(js);
  js.close();

  if (input_error || !tracks_ok || !video_ok || !summary_ok) {
    if (input_error) {
      err = read_err + "; outputs for frames 1.." + std::to_string(frame) + " left as *.partial files in " + o.out_dir;
      return 1;
    }
    err = "writing the outputs in '" + o.out_dir + "' failed (disk full?); they are left as *.partial files";
    return 3;
  }
  fs::rename(tracks_tmp, r.tracks_path, ec);
  if (!ec) fs::rename(followed_tmp, r.followed_path, ec);
  if (!ec && o.write_video) fs::rename(video_tmp, r.video_path, ec);
  if (!ec) fs::rename(summary_tmp, r.summary_path, ec);
  if (ec) {
    err = "cannot rename the outputs in '" + o.out_dir + "': " + ec.message();
    return 3;
  }
  if (o.write_video && o.mp4 && find_on_path("ffmpeg")) {
    const std::string mp4 = o.out_dir + "/annotated.mp4";
    const std::string cmd = "ffmpeg -y -loglevel error -i '" + r.video_path + "' -c:v libx264 -pix_fmt yuv420p '" + mp4 +
                            "' < /dev/null";
    if (std::system(cmd.c_str()) == 0) r.mp4_path = mp4;
    else std::fprintf(stderr, "kestrel-replay: warning: ffmpeg could not write %s (annotated.y4m is complete)\n", mp4.c_str());
  }
  return 0;
}

}  // namespace kestrel::app::replay
