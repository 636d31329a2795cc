#include "app/sim/sim_report.h"

#include <cstdio>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <opencv2/imgproc.hpp>

#include "app/sim/malloc_counter.h"
#include "hal/sim/vehicle.h"

namespace kestrel::app::sim {
namespace {
namespace hs = kestrel::hal::sim;

const char* state_name(int s) {
  switch (s) {
    case 0: return "idle";
    case 1: return "acquire";
    case 2: return "follow";
    case 3: return "lost";
    case 4: return "hold";
  }
  return "?";
}

// Minimal SVG line plot: panels stacked vertically, each with one series.
struct Series {
  std::string label;
  std::vector<double> t, y;
  const char* colour;
};
void svg_panels(const std::string& path, const std::string& title, const std::vector<Series>& panels,
                const std::string& xlabel) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) return;
  const int W = 900, PH = 220, M = 60;
  const int H = static_cast<int>(panels.size()) * (PH + 40) + 60;
  std::fprintf(f, "<svg xmlns='http://www.w3.org/2000/svg' width='%d' height='%d' font-family='sans-serif' font-size='12'>\n", W, H);
  std::fprintf(f, "<rect width='100%%' height='100%%' fill='white'/>\n<text x='%d' y='24' font-size='16'>%s</text>\n", M, title.c_str());
  for (std::size_t p = 0; p < panels.size(); ++p) {
    const Series& s = panels[p];
    const int y0 = 50 + static_cast<int>(p) * (PH + 40);
    double tmin = 0, tmax = 1, ymin = -0.1, ymax = 0.1;
    if (!s.t.empty()) {
      tmin = *std::min_element(s.t.begin(), s.t.end());
      tmax = std::max(tmin + 1e-6, *std::max_element(s.t.begin(), s.t.end()));
      for (double v : s.y) {
        if (std::isfinite(v)) {
          ymin = std::min(ymin, v);
          ymax = std::max(ymax, v);
        }
      }
    }
    const double pad = 0.05 * (ymax - ymin);
    ymin -= pad;
    ymax += pad;
    auto X = [&](double t) { return M + (W - M - 20) * (t - tmin) / (tmax - tmin); };
    auto Y = [&](double v) { return y0 + PH - PH * (v - ymin) / (ymax - ymin); };
    std::fprintf(f, "<rect x='%d' y='%d' width='%d' height='%d' fill='none' stroke='#888'/>\n", M, y0, W - M - 20, PH);
    if (ymin < 0 && ymax > 0) {
      std::fprintf(f, "<line x1='%d' y1='%.1f' x2='%d' y2='%.1f' stroke='#ccc'/>\n", M, Y(0), W - 20, Y(0));
    }
    std::fprintf(f, "<text x='%d' y='%d'>%s</text>\n", M + 5, y0 + 14, s.label.c_str());
    std::fprintf(f, "<text x='5' y='%d'>%.3g</text><text x='5' y='%d'>%.3g</text>\n", y0 + 10, ymax, y0 + PH, ymin);
    std::fprintf(f, "<text x='%d' y='%d'>%.1f</text><text x='%d' y='%d'>%.1f %s</text>\n", M, y0 + PH + 14, tmin, W - 90,
                 y0 + PH + 14, tmax, xlabel.c_str());
    std::fprintf(f, "<polyline fill='none' stroke='%s' stroke-width='1.2' points='", s.colour);
    const std::size_t step = std::max<std::size_t>(1, s.t.size() / 3000);
    for (std::size_t i = 0; i < s.t.size(); i += step) {
      if (std::isfinite(s.y[i])) std::fprintf(f, "%.1f,%.1f ", X(s.t[i]), Y(s.y[i]));
    }
    std::fprintf(f, "'/>\n");
  }
  std::fprintf(f, "</svg>\n");
  std::fclose(f);
}

void svg_topdown(const std::string& path, const std::vector<FrameSample>& s, const hs::World& w) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) return;
  double nmin = 1e9, nmax = -1e9, emin = 1e9, emax = -1e9;
  for (const auto& x : s) {
    nmin = std::min({nmin, x.veh_ned.x(), x.tgt_ne.x()});
    nmax = std::max({nmax, x.veh_ned.x(), x.tgt_ne.x()});
    emin = std::min({emin, x.veh_ned.y(), x.tgt_ne.y()});
    emax = std::max({emax, x.veh_ned.y(), x.tgt_ne.y()});
  }
  if (s.empty()) nmin = emin = -10, nmax = emax = 10;
  const double span = std::max(nmax - nmin, emax - emin) + 20;
  const double cn = 0.5 * (nmin + nmax), ce = 0.5 * (emin + emax);
  const int S = 800;
  auto X = [&](double e) { return S * (0.5 + (e - ce) / span); };  // east to the right
  auto Y = [&](double n) { return S * (0.5 - (n - cn) / span); };  // north up
  std::fprintf(f, "<svg xmlns='http://www.w3.org/2000/svg' width='%d' height='%d' font-family='sans-serif' font-size='12'>\n", S, S + 30);
  std::fprintf(f, "<rect width='100%%' height='100%%' fill='white'/>\n");
  for (std::size_t i = 0; i < w.config().structures.size(); ++i) {
    const auto& st = w.config().structures[i];
    if (st.kind == hs::StructureKind::kTree) {
      std::fprintf(f, "<circle cx='%.1f' cy='%.1f' r='%.1f' fill='#9c9' stroke='#585'/>\n", X(st.east_m), Y(st.north_m),
                   S * st.canopy_radius_m / span);
    } else {
      std::array<Eigen::Vector3d, 8> c;
      w.structure_box(i).corners(c);
      std::fprintf(f, "<polygon fill='#bbb' stroke='#666' points='");
      for (int k = 0; k < 4; ++k) std::fprintf(f, "%.1f,%.1f ", X(c[static_cast<std::size_t>(k)].y()), Y(c[static_cast<std::size_t>(k)].x()));
      std::fprintf(f, "'/>\n");
    }
  }
  auto path_of = [&](bool veh, const char* colour) {
    std::fprintf(f, "<polyline fill='none' stroke='%s' stroke-width='1.5' points='", colour);
    const std::size_t step = std::max<std::size_t>(1, s.size() / 3000);
    for (std::size_t i = 0; i < s.size(); i += step) {
      const double n = veh ? s[i].veh_ned.x() : s[i].tgt_ne.x(), e = veh ? s[i].veh_ned.y() : s[i].tgt_ne.y();
      std::fprintf(f, "%.1f,%.1f ", X(e), Y(n));
    }
    std::fprintf(f, "'/>\n");
  };
  path_of(false, '#' == '#' ? "#d22" : "");
  path_of(true, "#22d");
  std::fprintf(f, "<text x='10' y='%d'>top-down (north up, east right), %.0f m across: target (red), vehicle (blue)</text>\n", S + 20, span);
  std::fprintf(f, "</svg>\n");
  std::fclose(f);
}

double rms(const std::vector<double>& v) {
  if (v.empty()) return 0;
  double s = 0;
  for (double x : v) s += x * x;
  return std::sqrt(s / static_cast<double>(v.size()));
}
}  // namespace

bool Recorder::init(const hs::Scenario& sc, const hs::Simulator& sim, const std::string& out, bool video,
                    bool full_video, std::string& err) {
  sc_ = &sc;
  score_other_ = !sc.sim.designations.empty() || sc.pass.max_switches_to_other >= 0;
  const double fps = sc.sim.camera.fps;
  const std::size_t frames = static_cast<std::size_t>(std::min(sc.duration_s, kEvalWindowS) * fps) + 64;
  if (sc.duration_s > kEvalWindowS)
    std::printf("kestrel-sim: follow and MOT figures cover the first %.0f s of the %.0f s run\n", kEvalWindowS,
                sc.duration_s);
  samples_.reserve(frames);
  gt_rows_.reserve(frames * hs::kMaxTargets);
  hyp_rows_.reserve(frames * algo::kMaxTracks);
  const auto& k = sim.renderer().camera().intrinsics();
  fx_ = k.fx;
  fy_ = k.fy;
  cx_ = k.cx;
  cy_ = k.cy;
  video_ = video;
  for (auto& s : ring_) {
    if (video) s.bgr.create(k.height, k.width, CV_8UC3);
    s.used = false;
  }
  if (video) {
    const bool ffmpeg = !full_video && std::system("command -v ffmpeg > /dev/null 2>&1") == 0;
    int w = k.width, h = k.height, rate = static_cast<int>(std::lround(fps));
    if (ffmpeg) {
      video_file_ = out + "/video.mp4";
      const std::string cmd = "ffmpeg -y -loglevel error -f yuv4mpegpipe -i - -pix_fmt yuv420p '" + video_file_ + "'";
      y4m_ = ::popen(cmd.c_str(), "w");
      y4m_pipe_ = true;
    } else {
      if (!full_video) {
        video_scale_ = 2;
        video_every_ = 2;
        w = (k.width / 2) & ~1;
        h = (k.height / 2) & ~1;
        rate = std::max(1, rate / 2);
      }
      video_file_ = out + "/video.y4m";
      y4m_ = std::fopen(video_file_.c_str(), "wb");
    }
    if (!y4m_) {
      err = "cannot write " + video_file_;
      return false;
    }
    y4m_buf_.resize(1 << 20);
    std::setvbuf(y4m_, y4m_buf_.data(), _IOFBF, y4m_buf_.size());
    std::fprintf(y4m_, "YUV4MPEG2 W%d H%d F%d:1 Ip A1:1 C420jpeg\n", w, h, rate);
    yuv_.create(h * 3 / 2, w, CV_8UC1);
    if (video_scale_ > 1) small_.create(h, w, CV_8UC3);
    canvas_.create(k.height, k.width, CV_8UC3);
  }
  return true;
}

void Recorder::on_capture(FrameSample s, const hs::FrameTruth& truth, const hs::Renderer& r) {
  Slot& slot = ring_[ring_next_];
  ring_next_ = (ring_next_ + 1) % kRing;
  slot.truth = truth;
  slot.used = true;
  if (video_ && !truth.dropped) r.bgr().copyTo(slot.bgr);
  // Turns: heading rate above 0.15 rad/s, or starting to move.
  const bool moving = s.tgt_speed > 0.5;
  if (last_t_ >= 0 && s.t_s > last_t_) {
    const double rate = std::abs(hs::wrap_pi(s.tgt_heading - last_heading_)) / (s.t_s - last_t_);
    if ((rate > 0.15 && s.tgt_speed > 0.05) || (moving && !was_moving_)) last_turn_t_ = s.t_s;
  }
  last_t_ = s.t_s;
  last_heading_ = s.tgt_heading;
  was_moving_ = moving;
  s.yaw_valid = moving;
  s.yaw_err = hs::wrap_pi(s.yaw_rad - s.tgt_heading);
  s.yaw_counted = moving && s.t_s - last_turn_t_ > sc_->turn_exclusion_s;
  s.tracked = last_tracked_;
  if (s.t_s >= sc_->settle_s && s.t_s < kEvalWindowS && samples_.size() < samples_.capacity()) samples_.push_back(s);
}

void Recorder::on_vision(const Application& app, const hs::Simulator& sim) {
  const std::uint64_t counter = app.last_frame().frame_counter;
  const Slot* slot = nullptr;
  for (const auto& s : ring_) {
    if (s.used && s.truth.counter == counter) slot = &s;
  }
  if (slot == nullptr) return;
  const hs::FrameTruth& tr = slot->truth;
  const double t = static_cast<double>(tr.t_capture_ns) * 1e-9;
  const auto& tracks = app.vision().tracks.tracks;
  const bool eval = t < kEvalWindowS;
  const int frame = static_cast<int>(counter);
  auto to_box = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    eval::BoxPx box;
    box.x = fx_ * a.x() + cx_;
    box.y = fy_ * a.y() + cy_;
    box.w = std::max(1.0, fx_ * (b.x() - a.x()));
    box.h = std::max(1.0, fy_ * (b.y() - a.y()));
    return box;
  };
  for (std::size_t i = 0; i < tr.n_targets; ++i) {
    const hs::TargetTruth& tt = tr.targets[i];
    if (!tt.in_image || tt.visible < 0.5 || !tt.drawn || tt.vel_ne.norm() < 0.3) continue;
    if (eval && gt_rows_.size() < gt_rows_.capacity()) gt_rows_.push_back({frame, static_cast<int>(i) + 1, to_box(tt.box_min, tt.box_max), 1.0});
  }
  for (const auto& tk : tracks) {
    if (!eval || !tk.good || hyp_rows_.size() >= hyp_rows_.capacity()) continue;
    Eigen::Vector2d a(tk.box.x0, tk.box.y0), b(tk.box.x1, tk.box.y1);
    if (!(b.x() > a.x()) || !(b.y() > a.y())) {
      a = tk.pos.cast<double>() - Eigen::Vector2d(0.03, 0.03);
      b = tk.pos.cast<double>() + Eigen::Vector2d(0.03, 0.03);
    }
    hyp_rows_.push_back({frame, static_cast<int>(tk.id), to_box(a, b), 1.0});
  }
  bool ok = false;
  score_followed(app, sim, tr, t, ok);
  if (video_ && y4m_ != nullptr) {
    HeapPause pause;
    write_video_frame(app, *slot, ok);
  }
}

void Recorder::score_followed(const Application& app, const hs::Simulator& sim, const hs::FrameTruth& tr, double t,
                              bool& ok) {
  const auto& tracks = app.vision().tracks.tracks;
  // Is the followed target followed, by a track that is on it?
  const int fi = sim.world().followed_index();
  if (fi < 0 || t < sc_->settle_s) return;
  const hs::TargetTruth& ft = tr.targets[static_cast<std::size_t>(fi)];
  // A track is on target tt within this many pixels of its centre.
  const auto gate_of = [this](const hs::TargetTruth& tt) { return std::max(40.0, 0.75 * fx_ * (tt.box_max - tt.box_min).norm()); };
  const double gate_px = gate_of(ft);
  std::uint32_t nearest = 0;
  double best = 1e18;
  bool followed_on_target = false;
  for (const auto& tk : tracks) {
    const double d = fx_ * (tk.pos.cast<double>() - ft.eps_c).norm();
    // A followed track that is coasting (predicted through a brief detection gap, followed by
    // the controller for at most control.coast_s) counts when its prediction is on the target.
    if (!tk.good) {
      if (tk.id != 0 && tk.id == app.follow_status().target_id && app.follow_status().coasting && d <= gate_px)
        followed_on_target = true;
      continue;
    }
    if (d < best) {
      best = d;
      nearest = tk.id;
    }
    if (tk.id == app.follow_status().target_id && d <= gate_px) followed_on_target = true;
  }
  const bool following = app.follow_status().state == algo::FollowState::kFollow;
  ok = following && followed_on_target && ft.in_front;
  ++vision_frames_;
  if (ok && !acquired_) {
    acquired_ = true;
    acquired_at_s_ = t;
  }
  if (acquired_ && !ok) {
    ++lost_frames_;
    if (ft.visible < 0.5 || !ft.in_image) ++lost_frames_hidden_;
  }
  if (best <= gate_px && nearest != 0) {
    if (followed_track_ != 0 && nearest != followed_track_) ++followed_id_switches_;
    followed_track_ = nearest;
  }
  last_tracked_ = ok;
  if (!score_other_) return;
  // Following, but with the followed track on another target: not on the followed one (the
  // frame counts as lost) and within another's gate (gate_of), e.g. a look-alike. Each
  // such episode counts once. A track within both gates (side by side) is on the followed one.
  bool other = false;
  if (following && !followed_on_target) {
    for (const auto& tk : tracks) {
      if (tk.id == 0 || tk.id != app.follow_status().target_id || !tk.pos.allFinite()) continue;
      for (std::size_t j = 0; j < tr.n_targets; ++j) {
        const hs::TargetTruth& tj = tr.targets[j];
        if (static_cast<int>(j) == fi || !tj.in_front) continue;
        const double d = fx_ * (tk.pos.cast<double>() - tj.eps_c).norm();
        if (d <= gate_of(tj)) other = true;
      }
    }
  }
  if (other && !on_other_) ++switches_to_other_;
  if (other) ++other_frames_;
  on_other_ = other;
}

void Recorder::write_video_frame(const Application& app, const Slot& slot, bool followed_ok) {
  if (video_frames_++ % static_cast<std::uint64_t>(video_every_) != 0) return;
  slot.bgr.copyTo(canvas_);
  const algo::FrontendDebug& dbg = app.frontend_debug();
  for (const auto& f : dbg.features) {
    const cv::Point p(static_cast<int>(f.cur_px.x()), static_cast<int>(f.cur_px.y()));
    cv::Scalar c(0, 200, 0);
    if (f.label == algo::MotionLabel::kMoving) c = cv::Scalar(0, 0, 255);
    if (f.label == algo::MotionLabel::kParallax) c = cv::Scalar(255, 128, 0);
    cv::circle(canvas_, p, f.label == algo::MotionLabel::kMoving ? 3 : 2, c, 1);
  }
  const std::uint32_t fid = app.follow_status().target_id;
  for (const auto& tk : app.vision().tracks.tracks) {
    if (!tk.good) continue;
    const bool fol = tk.id == fid;
    const cv::Scalar c = fol ? cv::Scalar(0, 255, 255) : cv::Scalar(255, 0, 255);
    const cv::Point a(static_cast<int>(fx_ * tk.box.x0 + cx_), static_cast<int>(fy_ * tk.box.y0 + cy_));
    const cv::Point b(static_cast<int>(fx_ * tk.box.x1 + cx_), static_cast<int>(fy_ * tk.box.y1 + cy_));
    const cv::Point pc(static_cast<int>(fx_ * tk.pos.x() + cx_), static_cast<int>(fy_ * tk.pos.y() + cy_));
    cv::rectangle(canvas_, a, b, c, fol ? 2 : 1);
    cv::circle(canvas_, pc, 4, c, 2);
    char label[32];
    std::snprintf(label, sizeof label, "#%u%s", tk.id, fol ? " followed" : "");
    cv::putText(canvas_, label, a + cv::Point(0, -4), cv::FONT_HERSHEY_SIMPLEX, 0.45, c, 1);
  }
  const int fi = slot.truth.n_targets > 0 ? 0 : -1;
  (void)fi;
  char buf[160];
  std::snprintf(buf, sizeof buf, "t %.2f s  %s  %s  feat %zu moving %zu  tracks %zu", slot.truth.t_capture_ns * 1e-9,
                state_name(static_cast<int>(app.follow_status().state)), followed_ok ? "on target" : "-",
                dbg.features.size(), dbg.n_moving, app.vision().tracks.tracks.size());
  cv::putText(canvas_, buf, cv::Point(8, 18), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 3);
  cv::putText(canvas_, buf, cv::Point(8, 18), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(255, 255, 255), 1);
  if (video_scale_ > 1) {
    cv::resize(canvas_, small_, small_.size(), 0, 0, cv::INTER_AREA);
    cv::cvtColor(small_, yuv_, cv::COLOR_BGR2YUV_I420);
  } else {
    cv::cvtColor(canvas_, yuv_, cv::COLOR_BGR2YUV_I420);
  }
  std::fputs("FRAME\n", y4m_);
  std::fwrite(yuv_.data, 1, yuv_.total(), y4m_);
}

int Recorder::finish(Application& app, hs::Simulator& sim, const RunTotals& tot, const std::string& out) {
  bool video_ok = true;
  if (y4m_ != nullptr) {
    video_ok = y4m_pipe_ ? ::pclose(y4m_) == 0 : std::fclose(y4m_) == 0;
    y4m_ = nullptr;
  }
  const hs::Scenario& sc = *sc_;
  const double fps = sc.sim.camera.fps;
  // Follow and yaw errors.
  std::vector<double> en, ex, ey, yaw_c, yaw_all;
  double emax = 0;
  for (const auto& s : samples_) {
    if (s.err_valid) {
      en.push_back(s.err.norm());
      ex.push_back(s.err.x());
      ey.push_back(s.err.y());
      emax = std::max(emax, s.err.norm());
    }
    if (s.yaw_valid) yaw_all.push_back(s.yaw_err);
    if (s.yaw_counted) yaw_c.push_back(s.yaw_err);
  }
  eval::MatchOptions mo;
  mo.metric = eval::MatchMetric::kCenterDistance;
  mo.center_max_px = 60;
  const eval::ClearMotResult mot = eval::evaluate_mot(gt_rows_, hyp_rows_, mo);
  // A target never acquired counts as lost for the whole run (summary and check alike).
  const double lost_s = acquired_ ? static_cast<double>(lost_frames_) / fps : tot.sim_s;
  const double lost_hidden_s = static_cast<double>(lost_frames_hidden_) / fps;
  const rt::Executive& exe = app.executive();
  const auto& cnt = app.counters();
  const auto& fs = sim.fcu().stats();
  const auto& ss = sim.stats();
  // Pass criteria (deterministic ones here; timing ones in timing.json).
  struct Check {
    const char* name;
    double value, limit;
    bool max;  // value <= limit (else >=)
  };
  std::vector<Check> checks;
  const auto& p = sc.pass;
  if (p.max_lost_s >= 0) checks.push_back({"time_lost_s", lost_s, p.max_lost_s, true});
  if (p.follow_rms_max >= 0) checks.push_back({"follow_error_rms", rms(en), p.follow_rms_max, true});
  if (p.follow_max_max >= 0) checks.push_back({"follow_error_max", emax, p.follow_max_max, true});
  if (p.yaw_rms_max >= 0) checks.push_back({"yaw_error_rms", rms(yaw_c), p.yaw_rms_max, true});
  if (p.mota_min > -1e6 && p.mota_min != -1) checks.push_back({"mota", mot.mota, p.mota_min, false});
  if (p.max_id_switches >= 0) checks.push_back({"followed_id_switches", static_cast<double>(followed_id_switches_), p.max_id_switches, true});
  if (p.max_switches_to_other >= 0)
    checks.push_back({"switches_to_other", static_cast<double>(switches_to_other_), p.max_switches_to_other, true});
  if (p.max_heap_after_init >= 0) checks.push_back({"heap_allocs_after_init", static_cast<double>(tot.heap_after_init), p.max_heap_after_init, true});
  bool pass = true;
  for (const auto& c : checks) pass = pass && (c.max ? c.value <= c.limit : c.value >= c.limit);

  HeapPause pause;
  {
    std::FILE* f = std::fopen((out + "/summary.json").c_str(), "w");
    if (f) {
      std::fprintf(f, "{\n  \"scenario\": \"%s\",\n  \"seed\": %llu,\n  \"duration_s\": %.3f,\n", sc.name.c_str(),
                   static_cast<unsigned long long>(sc.sim.seed), tot.sim_s);
      std::fprintf(f, "  \"settle_s\": %.3f,\n  \"acquired\": %s,\n  \"acquired_at_s\": %.3f,\n", sc.settle_s,
                   acquired_ ? "true" : "false", acquired_at_s_);
      std::fprintf(f, "  \"follow_error_rms\": %.6f,\n  \"follow_error_max\": %.6f,\n  \"follow_error_x_rms\": %.6f,\n"
                      "  \"follow_error_y_rms\": %.6f,\n", rms(en), emax, rms(ex), rms(ey));
      std::fprintf(f, "  \"yaw_error_rms\": %.6f,\n  \"yaw_error_rms_incl_turns\": %.6f,\n  \"turn_exclusion_s\": %.3f,\n",
                   rms(yaw_c), rms(yaw_all), sc.turn_exclusion_s);
      std::fprintf(f, "  \"time_lost_s\": %.4f,\n  \"time_lost_target_hidden_s\": %.4f,\n  \"followed_id_switches\": %u,\n",
                   lost_s, lost_hidden_s, followed_id_switches_);
      if (score_other_)
        std::fprintf(f, "  \"designation\": {\"sent\": %u, \"skipped\": %u, \"time_on_other_s\": %.4f, \"switches_to_other\": %u},\n",
                     ss.designations_sent, ss.designations_skipped, static_cast<double>(other_frames_) / fps, switches_to_other_);
      std::fprintf(f, "  \"mot\": {\"mota\": %.6f, \"motp_px\": %.4f, \"gt\": %d, \"matches\": %d, \"false_positives\": %d, "
                      "\"misses\": %d, \"id_switches\": %d, \"fragmentations\": %d, \"idf1\": %.6f},\n",
                   mot.mota, mot.motp, mot.num_gt, mot.matches, mot.false_positives, mot.misses, mot.id_switches,
                   mot.fragmentations, mot.idf1);
      std::fprintf(f, "  \"deadline_slips\": %llu,\n  \"frames_skipped\": %llu,\n  \"deadline_overruns\": \"see timing.json (CPU-time measured)\",\n",
                   static_cast<unsigned long long>(exe.total_slips()), static_cast<unsigned long long>(exe.totals().frames_skipped));
      std::fprintf(f, "  \"heap_allocs_after_init\": %llu,\n  \"heap_counter_live\": %s,\n",
                   static_cast<unsigned long long>(tot.heap_after_init), tot.heap_counter_live ? "true" : "false");
      std::fprintf(f, "  \"app\": {\"frames\": %llu, \"camera_no_frame\": %llu, \"frontend_rejects\": %llu, \"setpoints\": %llu, "
                      "\"holds\": %llu, \"commands\": %llu, \"fcu_losses\": %llu, \"final_state\": \"%s\", \"losses\": %u, "
                      "\"reacquisitions\": %u},\n",
                   static_cast<unsigned long long>(cnt.frames), static_cast<unsigned long long>(cnt.camera_no_frame),
                   static_cast<unsigned long long>(cnt.frontend_rejects), static_cast<unsigned long long>(cnt.setpoints),
                   static_cast<unsigned long long>(cnt.holds), static_cast<unsigned long long>(cnt.commands),
                   static_cast<unsigned long long>(cnt.fcu_losses), state_name(static_cast<int>(app.follow_status().state)),
                   app.follow_status().losses, app.follow_status().reacquisitions);
      std::fprintf(f, "  \"sim\": {\"frames_rendered\": %llu, \"frames_dropped\": %llu, \"fcu_setpoints_accel\": %u, "
                      "\"fcu_setpoints_vel\": %u, \"fcu_hold_fallbacks\": %u, \"fcu_rx_bad_crc\": %u, \"uart_lost_bytes\": %llu, "
                      "\"uart_corrupted_bytes\": %llu, \"range_outliers\": %u, \"range_dropouts\": %u},\n",
                   static_cast<unsigned long long>(ss.frames_rendered), static_cast<unsigned long long>(ss.frames_dropped),
                   fs.setpoints_accel, fs.setpoints_vel, fs.hold_fallbacks, sim.fcu().rx_stats().bad_crc,
                   static_cast<unsigned long long>(sim.uart().to_fcu().stats().lost + sim.uart().to_companion().stats().lost),
                   static_cast<unsigned long long>(sim.uart().to_fcu().stats().corrupted + sim.uart().to_companion().stats().corrupted),
                   fs.range_outliers, fs.range_dropouts);
      std::fprintf(f, "  \"faults\": {");
      for (std::size_t k = 0; k < hs::kFaultKinds; ++k) {
        std::fprintf(f, "%s\"%s\": %u", k ? ", " : "", hs::to_string(static_cast<hs::FaultKind>(k)), ss.fault_activations[k]);
      }
      std::fprintf(f, "},\n  \"checks\": [");
      for (std::size_t i = 0; i < checks.size(); ++i) {
        const auto& c = checks[i];
        const bool ok = c.max ? c.value <= c.limit : c.value >= c.limit;
        std::fprintf(f, "%s\n    {\"name\": \"%s\", \"value\": %.6f, \"%s\": %.6f, \"pass\": %s}", i ? "," : "", c.name, c.value,
                     c.max ? "max" : "min", c.limit, ok ? "true" : "false");
      }
      std::fprintf(f, "\n  ],\n  \"pass\": %s\n}\n", pass ? "true" : "false");
      std::fclose(f);
    }
  }
  const double speedup = tot.wall_s > 0 ? tot.sim_s / tot.wall_s : 0;
  bool timing_pass = true;
  {
    std::FILE* f = std::fopen((out + "/timing.json").c_str(), "w");
    if (f) {
      std::fprintf(f, "{\n  \"wall_s\": %.3f,\n  \"sim_s\": %.3f,\n  \"speedup\": %.3f,\n  \"deadline_overruns\": %llu,\n  \"tasks\": [",
                   tot.wall_s, tot.sim_s, speedup, static_cast<unsigned long long>(exe.total_overruns()));
      for (std::size_t i = 0; i < exe.task_count(); ++i) {
        const auto& st = exe.stats(i);
        std::fprintf(f, "%s\n    {\"name\": \"%s\", \"budget_us\": %u, \"runs\": %llu, \"mean_us\": %.1f, \"p99_us\": %.1f, "
                        "\"max_us\": %.1f, \"overruns\": %llu}", i ? "," : "", exe.task(i).name, exe.task(i).budget_us,
                     static_cast<unsigned long long>(st.count()), st.mean_ns() / 1e3, st.percentile_ns(0.99) / 1e3,
                     st.max_ns() / 1e3, static_cast<unsigned long long>(st.overruns));
      }
      if (p.max_overruns >= 0) timing_pass = timing_pass && exe.total_overruns() <= p.max_overruns;
      double load[3] = {0, 0, 0};
      const int nl = ::getloadavg(load, 3);
      // How the cost is measured, so that an overrun count can be judged: each task's cost is the
      // CPU time of the executive's thread during the task (ThreadCpuClock); virtual time makes the
      // schedule itself exact, so overruns come only from CPU cost, which a loaded shared host
      // inflates (cache/SMT contention, steal time). The load average is recorded with it.
      std::fprintf(f, "\n  ],\n  \"cost_clock\": \"thread CPU time (CLOCK_THREAD_CPUTIME_ID)\",\n  \"host_load_avg_1min\": %.2f", nl > 0 ? load[0] : -1.0);
      std::fprintf(f, ",\n  \"tasks_p99_within_budget\": {");
      for (std::size_t i = 0; i < exe.task_count(); ++i) {
        const auto& st = exe.stats(i);
        std::fprintf(f, "%s\"%s\": %s", i ? ", " : "", exe.task(i).name,
                     st.percentile_ns(0.99) <= exe.task(i).budget_us * 1000.0 ? "true" : "false");
      }
      std::fprintf(f, "}");
      if (p.min_speedup >= 0) timing_pass = timing_pass && speedup >= p.min_speedup;
      std::fprintf(f, ",\n  \"timing_pass\": %s\n}\n", timing_pass ? "true" : "false");
      std::fclose(f);
    }
  }
  {
    std::FILE* f = std::fopen((out + "/errors.csv").c_str(), "w");
    if (f) {
      std::fprintf(f, "t_s,err_x,err_y,err_valid,yaw_err_rad,yaw_counted,state,tracked,veh_n,veh_e,veh_h,tgt_n,tgt_e,tgt_speed,tgt_visible\n");
      for (const auto& s : samples_) {
        std::fprintf(f, "%.4f,%.6f,%.6f,%d,%.6f,%d,%s,%d,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.2f\n", s.t_s, s.err.x(), s.err.y(),
                     s.err_valid ? 1 : 0, s.yaw_valid ? s.yaw_err : 0.0, s.yaw_counted ? 1 : 0, state_name(s.state),
                     s.tracked ? 1 : 0, s.veh_ned.x(), s.veh_ned.y(), -s.veh_ned.z(), s.tgt_ne.x(), s.tgt_ne.y(), s.tgt_speed,
                     s.visible);
      }
      std::fclose(f);
    }
  }
  {
    std::vector<Series> panels(3);
    panels[0] = {"x error, normalized virtual image plane", {}, {}, "#c22"};
    panels[1] = {"y error, normalized virtual image plane", {}, {}, "#22c"};
    panels[2] = {"yaw error, rad (target course - vehicle heading)", {}, {}, "#2a2"};
    for (const auto& s : samples_) {
      if (s.err_valid) {
        panels[0].t.push_back(s.t_s);
        panels[0].y.push_back(s.err.x());
        panels[1].t.push_back(s.t_s);
        panels[1].y.push_back(s.err.y());
      }
      if (s.yaw_valid) {
        panels[2].t.push_back(s.t_s);
        panels[2].y.push_back(s.yaw_err);
      }
    }
    svg_panels(out + "/errors.svg", "kestrel-sim " + sc.name + ": follow errors (cf. paper Fig. 9)", panels, "s");
    svg_topdown(out + "/topdown.svg", samples_, sim.world());
  }
  if (video_ && !video_ok) std::fprintf(stderr, "kestrel-sim: writing %s failed\n", video_file_.c_str());
  std::printf("kestrel-sim %s (seed %llu): %.1f s simulated in %.1f s wall (%.1fx real time)\n", sc.name.c_str(),
              static_cast<unsigned long long>(sc.sim.seed), tot.sim_s, tot.wall_s, speedup);
  std::printf("  acquired %s at %.2f s; lost %.2f s; follow error RMS %.4f max %.4f; yaw RMS %.3f rad (excl. turns)\n",
              acquired_ ? "yes" : "NO", acquired_at_s_, lost_s, rms(en), emax, rms(yaw_c));
  std::printf("  MOTA %.3f, ID switches %d (followed %u); overruns %llu, slips %llu; heap after init %llu\n", mot.mota,
              mot.id_switches, followed_id_switches_, static_cast<unsigned long long>(exe.total_overruns()),
              static_cast<unsigned long long>(exe.total_slips()), static_cast<unsigned long long>(tot.heap_after_init));
  if (score_other_)
    std::printf("  designations sent %u (skipped %u); on another target %.2f s, switches to another %u\n", ss.designations_sent,
                ss.designations_skipped, static_cast<double>(other_frames_) / fps, switches_to_other_);
  for (const auto& c : checks) {
    const bool ok = c.max ? c.value <= c.limit : c.value >= c.limit;
    std::printf("  %-4s %-24s %.4f (%s %.4f)\n", ok ? "ok" : "FAIL", c.name, c.value, c.max ? "<=" : ">=", c.limit);
  }
  for (std::size_t i = 0; i < exe.task_count(); ++i) {
    const auto& st = exe.stats(i);
    if (st.overruns == 0 && st.percentile_ns(0.99) <= exe.task(i).budget_us * 500.0) continue;
    std::printf("  timing %-8s mean %.0f us, p99 %.0f us, max %.0f us vs budget %u us: %llu overruns in %llu runs (thread CPU time)\n",
                exe.task(i).name, st.mean_ns() / 1e3, st.percentile_ns(0.99) / 1e3, st.max_ns() / 1e3, exe.task(i).budget_us,
                static_cast<unsigned long long>(st.overruns), static_cast<unsigned long long>(st.count()));
  }
  std::printf("  %s; timing %s\n", pass ? "PASS" : "FAIL", timing_pass ? "ok" : "FAIL (see timing.json)");
  std::printf("  outputs in %s: summary.json timing.json errors.csv errors.svg topdown.svg fcu_link.tlog%s%s%s\n", out.c_str(),
              video_ ? " " : "", video_ ? video_file_.substr(out.size() + 1).c_str() : "",
              video_ && video_scale_ > 1 ? " (half size and rate: --full-video for the whole)" : "");
  return pass ? 0 : 1;
}

}  // namespace kestrel::app::sim
