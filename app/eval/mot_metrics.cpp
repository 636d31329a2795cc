#include "app/eval/mot_metrics.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>

#include "app/eval/hungarian.h"

namespace kestrel::app::eval {

namespace {

bool read_file(const std::string& path, std::string& text, std::string& err) {
  std::ifstream f(path, std::ios::binary);
  if (!f) {
    err = "'" + path + "': cannot open the file";
    return false;
  }
  std::ostringstream ss;
  ss << f.rdbuf();
  if (f.bad()) {
    err = "'" + path + "': read error";
    return false;
  }
  text = ss.str();
  return true;
}

std::string trim(const std::string& s) {
  std::size_t a = 0, b = s.size();
  while (a < b && (s[a] == ' ' || s[a] == '\t' || s[a] == '\r' || s[a] == '\n')) ++a;
  while (b > a && (s[b - 1] == ' ' || s[b - 1] == '\t' || s[b - 1] == '\r' || s[b - 1] == '\n')) --b;
  return s.substr(a, b - a);
}

// Splits on commas; if there is no comma, on runs of blanks.
std::vector<std::string> split_fields(const std::string& line) {
  std::vector<std::string> out;
  if (line.find(',') != std::string::npos) {
    std::string cur;
    for (char c : line) {
      if (c == ',') {
        out.push_back(trim(cur));
        cur.clear();
      } else {
        cur.push_back(c);
      }
    }
    out.push_back(trim(cur));
  } else {
    std::istringstream ss(line);
    std::string tok;
    while (ss >> tok) out.push_back(tok);
  }
  return out;
}

// Whole-field number (NaN allowed; the caller decides).
bool parse_number(const std::string& s, double& v) {
  if (s.empty()) return false;
  errno = 0;
  char* end = nullptr;
  v = std::strtod(s.c_str(), &end);
  return end != nullptr && *end == '\0' && errno != ERANGE;
}

std::string where(const std::string& name, int line) { return "'" + name + "' line " + std::to_string(line) + ": "; }

bool has_letter_other_than_nan(const std::string& line) {
  std::string low;
  for (char c : line) low.push_back(static_cast<char>(std::tolower(static_cast<unsigned char>(c))));
  std::size_t p;
  while ((p = low.find("nan")) != std::string::npos) low.erase(p, 3);
  for (char c : low)
    if (c != 'e' && std::isalpha(static_cast<unsigned char>(c))) return true;
  return false;
}

}  // namespace

bool parse_mot_text(const std::string& text, const std::string& name, std::vector<MotRow>& out,
                    std::string& err, bool is_gt) {
  out.clear();
  std::istringstream in(text);
  std::string raw;
  int line_no = 0;
  while (std::getline(in, raw)) {
    ++line_no;
    const std::string line = trim(raw);
    if (line.empty() || line[0] == '#') continue;
    const std::vector<std::string> f = split_fields(line);
    if (f.size() < 6) {
      err = where(name, line_no) + "expected at least 6 fields (frame,id,bb_left,bb_top,bb_width,bb_height), got " +
            std::to_string(f.size());
      return false;
    }
    double v[7] = {0, 0, 0, 0, 0, 0, 1};
    const std::size_t n = std::min<std::size_t>(f.size(), 7);
    for (std::size_t i = 0; i < n; ++i) {
      if (!parse_number(f[i], v[i]) || !std::isfinite(v[i])) {
        err = where(name, line_no) + "field " + std::to_string(i + 1) + " ('" + f[i] + "') is not a finite number";
        return false;
      }
    }
    if (v[0] < 1 || v[0] != std::floor(v[0]) || v[0] > 1e9) {
      err = where(name, line_no) + "frame must be an integer >= 1 (MOTChallenge frames are 1-based)";
      return false;
    }
    if (v[1] != std::floor(v[1]) || std::fabs(v[1]) > 2e9) {
      err = where(name, line_no) + "id must be an integer";
      return false;
    }
    if (v[4] < 0 || v[5] < 0) {
      err = where(name, line_no) + "negative box width or height";
      return false;
    }
    MotRow r;
    r.frame = static_cast<int>(v[0]);
    r.id = static_cast<int>(v[1]);
    r.box = {v[2], v[3], v[4], v[5]};
    r.conf = v[6];
    if (is_gt && f.size() >= 7 && r.conf == 0) continue;  // MOTChallenge "ignore" row
    out.push_back(r);
  }
  return true;
}

bool load_mot_file(const std::string& path, std::vector<MotRow>& out, std::string& err, bool is_gt) {
  std::string text;
  if (!read_file(path, text, err)) return false;
  return parse_mot_text(text, path, out, err, is_gt);
}

bool parse_single_target_gt(const std::string& text, const std::string& name, SingleTargetGt& out,
                            std::string& err) {
  out = SingleTargetGt{};
  std::istringstream in(text);
  std::string raw;
  int line_no = 0;
  int data_lines = 0;
  bool header_seen = false;
  while (std::getline(in, raw)) {
    ++line_no;
    const std::string line = trim(raw);
    if (line.empty() || line[0] == '#') continue;
    if (!header_seen && data_lines == 0 && has_letter_other_than_nan(line)) {
      header_seen = true;  // e.g. "idx,src_frame,x,y,w,h"
      continue;
    }
    const std::vector<std::string> f = split_fields(line);
    double v[6];
    if (f.size() != 4 && f.size() != 6) {
      err = where(name, line_no) + "expected 4 fields (x,y,w,h) or 6 (idx,src_frame,x,y,w,h), got " +
            std::to_string(f.size());
      return false;
    }
    for (std::size_t i = 0; i < f.size(); ++i) {
      if (!parse_number(f[i], v[i]) || std::isinf(v[i])) {
        err = where(name, line_no) + "field " + std::to_string(i + 1) + " ('" + f[i] + "') is not a number";
        return false;
      }
    }
    ++data_lines;
    int frame = data_lines;
    const double* b = v;
    if (f.size() == 6) {
      if (!std::isfinite(v[0]) || v[0] < 1 || v[0] != std::floor(v[0])) {
        err = where(name, line_no) + "idx must be an integer >= 1";
        return false;
      }
      frame = static_cast<int>(v[0]);
      b = v + 2;
    }
    if (!out.frame.empty() && frame <= out.frame.back()) {
      err = where(name, line_no) + "frame numbers must increase";
      return false;
    }
    const bool vis = std::isfinite(b[0]) && std::isfinite(b[1]) && std::isfinite(b[2]) && std::isfinite(b[3]);
    const bool any_nan = std::isnan(b[0]) || std::isnan(b[1]) || std::isnan(b[2]) || std::isnan(b[3]);
    if (!vis && !any_nan) {
      err = where(name, line_no) + "box is not finite";
      return false;
    }
    if (vis && (b[2] < 0 || b[3] < 0)) {
      err = where(name, line_no) + "negative box width or height";
      return false;
    }
    out.frame.push_back(frame);
    out.visible.push_back(vis && b[2] > 0 && b[3] > 0);
    out.box.push_back(vis ? BoxPx{b[0], b[1], b[2], b[3]} : BoxPx{});
  }
  if (out.frame.empty()) {
    err = "'" + name + "': no ground-truth lines";
    return false;
  }
  return true;
}

bool load_single_target_gt(const std::string& path, SingleTargetGt& out, std::string& err) {
  std::string text;
  if (!read_file(path, text, err)) return false;
  return parse_single_target_gt(text, path, out, err);
}

double iou(const BoxPx& a, const BoxPx& b) {
  const double x0 = std::max(a.x, b.x), y0 = std::max(a.y, b.y);
  const double x1 = std::min(a.x + a.w, b.x + b.w), y1 = std::min(a.y + a.h, b.y + b.h);
  const double inter = std::max(0.0, x1 - x0) * std::max(0.0, y1 - y0);
  const double uni = a.w * a.h + b.w * b.h - inter;
  return uni > 0 ? inter / uni : 0.0;
}

double center_distance(const BoxPx& a, const BoxPx& b) {
  return std::hypot((a.x + 0.5 * a.w) - (b.x + 0.5 * b.w), (a.y + 0.5 * a.h) - (b.y + 0.5 * b.h));
}

bool match_cost(const BoxPx& gt, const BoxPx& hyp, const MatchOptions& o, double& cost) {
  if (o.metric == MatchMetric::kIou) {
    const double v = iou(gt, hyp);
    cost = 1.0 - v;
    return v > 0 && v >= o.iou_min;
  }
  if (o.metric == MatchMetric::kCentreOrIou) {
    const double v = iou(gt, hyp);
    cost = 1.0 - v;
    const double cx = hyp.x + 0.5 * hyp.w, cy = hyp.y + 0.5 * hyp.h;
    const bool inside = cx >= gt.x && cx <= gt.x + gt.w && cy >= gt.y && cy <= gt.y + gt.h;
    return inside || (v > 0 && v >= o.iou_min);
  }
  cost = center_distance(gt, hyp);
  return cost <= o.center_max_px;
}

namespace {
std::map<int, std::vector<const MotRow*>> by_frame(const std::vector<MotRow>& rows) {
  std::map<int, std::vector<const MotRow*>> m;
  for (const MotRow& r : rows) m[r.frame].push_back(&r);
  return m;
}
}  // namespace

ClearMotResult evaluate_mot(const std::vector<MotRow>& gt, const std::vector<MotRow>& hyp, const MatchOptions& o) {
  ClearMotResult r;
  const auto G = by_frame(gt), H = by_frame(hyp);
  std::set<int> frames;
  for (const auto& kv : G) frames.insert(kv.first);
  for (const auto& kv : H) frames.insert(kv.first);
  std::vector<int> gt_ids, hyp_ids;
  {
    std::set<int> a, b;
    for (const MotRow& x : gt) a.insert(x.id);
    for (const MotRow& x : hyp) b.insert(x.id);
    gt_ids.assign(a.begin(), a.end());
    hyp_ids.assign(b.begin(), b.end());
  }
  std::map<int, std::size_t> gi, hi;
  for (std::size_t i = 0; i < gt_ids.size(); ++i) gi[gt_ids[i]] = i;
  for (std::size_t i = 0; i < hyp_ids.size(); ++i) hi[hyp_ids[i]] = i;
  std::vector<double> id_tp(gt_ids.size() * hyp_ids.size(), 0.0);

  std::map<int, int> last_match;                 // gt id -> hyp id
  std::map<int, std::vector<char>> history;      // gt id -> tracked flag per frame it is present
  double cost_sum = 0;
  const std::vector<const MotRow*> none;
  for (int f : frames) {
    ++r.frames;
    const auto git = G.find(f);
    const auto hit = H.find(f);
    const std::vector<const MotRow*>& g = git == G.end() ? none : git->second;
    const std::vector<const MotRow*>& h = hit == H.end() ? none : hit->second;
    r.num_gt += static_cast<int>(g.size());
    r.num_hyp += static_cast<int>(h.size());
    // Pairwise costs (shared by CLEAR-MOT and IDF1).
    std::vector<double> c(g.size() * h.size(), kForbidden);
    for (std::size_t i = 0; i < g.size(); ++i)
      for (std::size_t j = 0; j < h.size(); ++j) {
        double cost;
        if (match_cost(g[i]->box, h[j]->box, o, cost)) {
          c[i * h.size() + j] = cost;
          id_tp[gi[g[i]->id] * hyp_ids.size() + hi[h[j]->id]] += 1.0;
        }
      }
    std::vector<int> g_to_h(g.size(), -1);
    std::vector<char> h_used(h.size(), 0);
    // 1) keep last frame's correspondences that are still valid
    for (std::size_t i = 0; i < g.size(); ++i) {
      const auto lm = last_match.find(g[i]->id);
      if (lm == last_match.end()) continue;
      for (std::size_t j = 0; j < h.size(); ++j) {
        if (!h_used[j] && h[j]->id == lm->second && c[i * h.size() + j] < kForbidden) {
          g_to_h[i] = static_cast<int>(j);
          h_used[j] = 1;
          break;
        }
      }
    }
    // 2) Hungarian on the rest
    std::vector<std::size_t> ri, cj;
    for (std::size_t i = 0; i < g.size(); ++i)
      if (g_to_h[i] < 0) ri.push_back(i);
    for (std::size_t j = 0; j < h.size(); ++j)
      if (!h_used[j]) cj.push_back(j);
    if (!ri.empty() && !cj.empty()) {
      std::vector<double> sub(ri.size() * cj.size());
      for (std::size_t a = 0; a < ri.size(); ++a)
        for (std::size_t b = 0; b < cj.size(); ++b) sub[a * cj.size() + b] = c[ri[a] * h.size() + cj[b]];
      const std::vector<int> as = hungarian(sub, ri.size(), cj.size());
      for (std::size_t a = 0; a < ri.size(); ++a) {
        if (as[a] < 0) continue;
        const std::size_t i = ri[a], j = cj[static_cast<std::size_t>(as[a])];
        if (c[i * h.size() + j] >= kForbidden) continue;
        g_to_h[i] = static_cast<int>(j);
        h_used[j] = 1;
        const auto lm = last_match.find(g[i]->id);
        if (lm != last_match.end() && lm->second != h[j]->id) ++r.id_switches;
      }
    }
    for (std::size_t i = 0; i < g.size(); ++i) {
      const bool tracked = g_to_h[i] >= 0;
      history[g[i]->id].push_back(tracked ? 1 : 0);
      if (tracked) {
        const std::size_t j = static_cast<std::size_t>(g_to_h[i]);
        ++r.matches;
        cost_sum += c[i * h.size() + j];
        last_match[g[i]->id] = h[j]->id;
      } else {
        ++r.misses;
      }
    }
    for (std::size_t j = 0; j < h.size(); ++j)
      if (!h_used[j]) ++r.false_positives;
  }
  r.mota = r.num_gt > 0 ? 1.0 - static_cast<double>(r.misses + r.false_positives + r.id_switches) / r.num_gt : 0.0;
  if (r.matches > 0) {
    const double mean = cost_sum / r.matches;
    r.motp = o.metric == MatchMetric::kIou ? 1.0 - mean : mean;
  }
  r.gt_ids = static_cast<int>(gt_ids.size());
  r.hyp_ids = static_cast<int>(hyp_ids.size());
  for (const auto& kv : history) {
    const std::vector<char>& hs = kv.second;
    int first = -1, last = -1, n = 0;
    for (std::size_t k = 0; k < hs.size(); ++k)
      if (hs[k]) {
        if (first < 0) first = static_cast<int>(k);
        last = static_cast<int>(k);
        ++n;
      }
    for (int k = first + 1; first >= 0 && k <= last; ++k)
      if (hs[static_cast<std::size_t>(k - 1)] && !hs[static_cast<std::size_t>(k)]) ++r.fragmentations;
    const double ratio = hs.empty() ? 0.0 : static_cast<double>(n) / static_cast<double>(hs.size());
    if (ratio >= 0.8) ++r.mostly_tracked;
    else if (ratio < 0.2) ++r.mostly_lost;
    else ++r.partially_tracked;
  }
  // IDF1: maximise the identity true positives with one global assignment.
  if (!gt_ids.empty() && !hyp_ids.empty()) {
    std::vector<double> neg(id_tp.size());
    for (std::size_t k = 0; k < id_tp.size(); ++k) neg[k] = -id_tp[k];
    const std::vector<int> as = hungarian(neg, gt_ids.size(), hyp_ids.size());
    for (std::size_t i = 0; i < gt_ids.size(); ++i) {
      if (as[i] < 0) continue;
      const double tp = id_tp[i * hyp_ids.size() + static_cast<std::size_t>(as[i])];
      if (tp <= 0) continue;
      r.idtp += static_cast<int>(tp);
      r.id_map[gt_ids[i]] = hyp_ids[static_cast<std::size_t>(as[i])];
    }
  }
  r.idfn = r.num_gt - r.idtp;
  r.idfp = r.num_hyp - r.idtp;
  const int den = 2 * r.idtp + r.idfp + r.idfn;
  r.idf1 = den > 0 ? 2.0 * r.idtp / den : 0.0;
  r.idp = r.num_hyp > 0 ? static_cast<double>(r.idtp) / r.num_hyp : 0.0;
  r.idr = r.num_gt > 0 ? static_cast<double>(r.idtp) / r.num_gt : 0.0;
  return r;
}

SingleTargetResult evaluate_single_target(const SingleTargetGt& gt, const std::vector<MotRow>& hyp,
                                          const MatchOptions& o) {
  SingleTargetResult r;
  const auto H = by_frame(hyp);
  std::map<int, int> frames_by_id;
  int run = 0, prev_id = 0;
  double cost_sum = 0, iou_sum = 0;
  long others = 0;
  bool ever_covered = false, in_loss = false;
  int loss_frames = 0;
  for (std::size_t k = 0; k < gt.frame.size(); ++k) {
    ++r.frames;
    const auto hit = H.find(gt.frame[k]);
    const int nh = hit == H.end() ? 0 : static_cast<int>(hit->second.size());
    if (!gt.visible[k]) {
      others += nh;
      continue;  // an invisible frame neither counts nor breaks a run
    }
    ++r.visible_frames;
    int best_id = 0;
    double best = kForbidden;
    if (hit != H.end()) {
      for (const MotRow* h : hit->second) {
        double cost;
        if (match_cost(gt.box[k], h->box, o, cost) && cost < best) {
          best = cost;
          best_id = h->id;
        }
      }
    }
    if (best < kForbidden) {
      if (in_loss) r.reacquire_frames.push_back(loss_frames);
      in_loss = false;
      ever_covered = true;
      ++r.covered_frames;
      cost_sum += best;
      for (const MotRow* h : hit->second)
        if (h->id == best_id) {
          iou_sum += iou(gt.box[k], h->box);
          break;
        }
      ++frames_by_id[best_id];
      if (prev_id != 0 && best_id != prev_id) ++r.id_changes;
      prev_id = best_id;
      r.longest_run = std::max(r.longest_run, ++run);
      others += nh - 1;
    } else {
      if (ever_covered && !in_loss) {
        in_loss = true;
        loss_frames = 0;
      }
      if (in_loss) ++loss_frames;
      run = 0;
      others += nh;
    }
  }
  if (in_loss) r.reacquire_frames.push_back(-1);
  r.mean_iou = r.covered_frames > 0 ? iou_sum / r.covered_frames : 0.0;
  r.coverage = r.visible_frames > 0 ? static_cast<double>(r.covered_frames) / r.visible_frames : 0.0;
  r.distinct_ids = static_cast<int>(frames_by_id.size());
  for (const auto& kv : frames_by_id)
    if (kv.second > r.dominant_frames) {
      r.dominant_frames = kv.second;
      r.dominant_id = kv.first;
    }
  r.dominant_coverage = r.visible_frames > 0 ? static_cast<double>(r.dominant_frames) / r.visible_frames : 0.0;
  r.one_id_covers_most = 2 * r.dominant_frames > r.visible_frames;
  r.mean_other_tracks = r.frames > 0 ? static_cast<double>(others) / r.frames : 0.0;
  r.mean_cost = r.covered_frames > 0 ? cost_sum / r.covered_frames : 0.0;
  return r;
}

std::vector<MotRow> single_target_to_mot(const SingleTargetGt& gt) {
  std::vector<MotRow> out;
  for (std::size_t k = 0; k < gt.frame.size(); ++k)
    if (gt.visible[k]) out.push_back(MotRow{gt.frame[k], 1, gt.box[k], 1.0});
  return out;
}

namespace {
std::string fmt(double v, int prec = 4) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", prec, v);
  return b;
}
std::string threshold_text(const MatchOptions& o) {
  if (o.metric == MatchMetric::kCentreOrIou) return "centre inside or iou >= " + fmt(o.iou_min, 3);
  return o.metric == MatchMetric::kIou ? "iou >= " + fmt(o.iou_min, 3) : "centre distance <= " + fmt(o.center_max_px, 2) + " px";
}
}  // namespace

std::string format_mot(const ClearMotResult& r, const MatchOptions& o) {
  std::ostringstream s;
  s << "match: " << threshold_text(o) << "\n"
    << "frames: " << r.frames << "\n"
    << "gt_boxes: " << r.num_gt << "\n"
    << "track_boxes: " << r.num_hyp << "\n"
    << "gt_ids: " << r.gt_ids << "\n"
    << "track_ids: " << r.hyp_ids << "\n"
    << "matches: " << r.matches << "\n"
    << "false_positives: " << r.false_positives << "\n"
    << "misses: " << r.misses << "\n"
    << "id_switches: " << r.id_switches << "\n"
    << "fragmentations: " << r.fragmentations << "\n"
    << "MOTA: " << fmt(r.mota) << "\n"
    << (o.metric == MatchMetric::kIou ? "MOTP_iou: " : "MOTP_px: ") << fmt(r.motp) << "\n"
    << "mostly_tracked: " << r.mostly_tracked << "\n"
    << "partially_tracked: " << r.partially_tracked << "\n"
    << "mostly_lost: " << r.mostly_lost << "\n"
    << "IDTP: " << r.idtp << "\n"
    << "IDFP: " << r.idfp << "\n"
    << "IDFN: " << r.idfn << "\n"
    << "IDP: " << fmt(r.idp) << "\n"
    << "IDR: " << fmt(r.idr) << "\n"
    << "IDF1: " << fmt(r.idf1) << "\n";
  return s.str();
}

std::string format_single_target(const SingleTargetResult& r, const MatchOptions& o) {
  std::ostringstream s;
  s << "match: " << threshold_text(o) << "\n"
    << "gt_frames: " << r.frames << "\n"
    << "visible_frames: " << r.visible_frames << "\n"
    << "covered_frames: " << r.covered_frames << "\n"
    << "coverage: " << fmt(r.coverage) << "\n"
    << "longest_run: " << r.longest_run << "\n"
    << "dominant_id: " << r.dominant_id << "\n"
    << "dominant_frames: " << r.dominant_frames << "\n"
    << "dominant_coverage: " << fmt(r.dominant_coverage) << "\n"
    << "one_id_covers_most: " << (r.one_id_covers_most ? "yes" : "no") << "\n"
    << "distinct_ids: " << r.distinct_ids << "\n"
    << "id_changes: " << r.id_changes << "\n"
    << "mean_other_tracks: " << fmt(r.mean_other_tracks, 3) << "\n"
    << "mean_iou: " << fmt(r.mean_iou) << "\n";
  if (o.metric == MatchMetric::kCenterDistance) s << "mean_centre_dist_px: " << fmt(r.mean_cost) << "\n";
  s << "losses: " << r.reacquire_frames.size() << "\n"
    << "reacquire_frames: [";
  for (std::size_t i = 0; i < r.reacquire_frames.size(); ++i) s << (i ? ", " : "") << r.reacquire_frames[i];
  s << "]\n";
  return s.str();
}

}  // namespace kestrel::app::eval
