// Tracking evaluation (host tool, kestrel-eval; not part of the flight loop, so it uses the heap).
//
// * MOTChallenge text files: `frame,id,bb_left,bb_top,bb_width,bb_height,conf,x,y,z` in pixels,
//   1-based frames. Ground-truth rows whose conf column is 0 are MOTChallenge's "ignore" rows and
//   are skipped; every tracker row counts.
// * CLEAR-MOT (Bernardin & Stiefelhagen 2008, as py-motmetrics computes it): per frame, a
//   ground-truth object keeps the hypothesis it was matched to last time if that pair is still
//   within the threshold; the rest are matched by a minimum-cost Hungarian assignment on
//   1 - IoU (IoU >= iou_min) or on centre distance (<= center_max_px). A match whose hypothesis
//   differs from the object's previous one is an ID switch; a fragmentation is a tracked ->
//   missed transition between an object's first and last tracked frame.
//   MOTA = 1 - (FN + FP + IDSW) / GT. MOTP = mean IoU of the matches (IoU mode, higher is better)
//   or mean centre distance in pixels (centre mode, lower is better).
// * IDF1 (Ristani et al. 2016): one global bipartite matching of ground-truth IDs to track IDs
//   maximising the frames in which the matched pair is within the threshold (IDTP);
//   IDF1 = 2 IDTP / (2 IDTP + IDFP + IDFN).
// * Single target (UAV123 style: one box per frame, NaN = not visible): the fraction of visible
//   frames where the best-matching track covers the target, the longest covered run, and how much
//   of it the single most frequent ID covers.
#pragma once
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace kestrel::app::eval {

struct BoxPx {
  double x = 0, y = 0, w = 0, h = 0;  // top-left corner, size (pixels)
};

struct MotRow {
  int frame = 0;  // 1-based
  int id = 0;
  BoxPx box;
  double conf = 1;
};

// One box (or none) per frame, frames 1..N.
struct SingleTargetGt {
  std::vector<int> frame;      // 1-based frame numbers, ascending
  std::vector<bool> visible;   // false: NaN row
  std::vector<BoxPx> box;      // meaningful only where visible
};

// Parsers: false + a message naming the file and the line on any malformed line.
bool load_mot_file(const std::string& path, std::vector<MotRow>& out, std::string& err, bool is_gt);
bool parse_mot_text(const std::string& text, const std::string& name, std::vector<MotRow>& out,
                    std::string& err, bool is_gt);
// Accepts `x,y,w,h` lines (line n = frame n; also tab/space separated) or the
// `idx,src_frame,x,y,w,h` CSV with a header line; NaN fields = not visible.
bool load_single_target_gt(const std::string& path, SingleTargetGt& out, std::string& err);
bool parse_single_target_gt(const std::string& text, const std::string& name, SingleTargetGt& out,
                            std::string& err);

// kCentreOrIou (single target): a box counts when its centre is inside the ground-truth box or
// its IoU is at least iou_min (kestrel-eval --single-target uses it with 0.3 unless --iou or
// --center-dist is given); its cost is 1 - IoU.
enum class MatchMetric { kIou, kCenterDistance, kCentreOrIou };
struct MatchOptions {
  MatchMetric metric = MatchMetric::kIou;
  double iou_min = 0.5;          // kIou: a pair matches when IoU >= iou_min
  double center_max_px = 20.0;   // kCenterDistance: when the centre distance <= this
};

double iou(const BoxPx& a, const BoxPx& b);
double center_distance(const BoxPx& a, const BoxPx& b);
// true + cost (1 - IoU or distance) if the pair is within the threshold.
bool match_cost(const BoxPx& gt, const BoxPx& hyp, const MatchOptions& o, double& cost);

struct ClearMotResult {
  int frames = 0;          // frames that hold any ground truth or hypothesis
  int num_gt = 0;          // ground-truth boxes
  int num_hyp = 0;         // hypothesis boxes
  int matches = 0;         // TP
  int false_positives = 0;
  int misses = 0;          // FN
  int id_switches = 0;
  int fragmentations = 0;
  double mota = 0;
  double motp = 0;         // mean IoU (kIou) or mean centre distance px (kCenterDistance)
  int gt_ids = 0, hyp_ids = 0;
  int mostly_tracked = 0, partially_tracked = 0, mostly_lost = 0;  // >= 80 %, else, < 20 %
  // IDF1
  int idtp = 0, idfp = 0, idfn = 0;
  double idf1 = 0, idp = 0, idr = 0;
  std::map<int, int> id_map;  // gt id -> hypothesis id of the global matching
};

ClearMotResult evaluate_mot(const std::vector<MotRow>& gt, const std::vector<MotRow>& hyp,
                            const MatchOptions& o);

struct SingleTargetResult {
  int frames = 0;               // ground-truth frames
  int visible_frames = 0;
  int covered_frames = 0;       // visible frames with a track within the threshold
  double coverage = 0;          // covered / visible
  int longest_run = 0;          // longest run of consecutive visible frames that are covered
  int dominant_id = 0;          // the ID that is the best match most often (0: none)
  int dominant_frames = 0;      // frames it is the best match
  double dominant_coverage = 0; // dominant_frames / visible
  bool one_id_covers_most = false;  // dominant_frames > half of the visible frames
  int distinct_ids = 0;         // IDs that were the best match at least once
  int id_changes = 0;           // changes of the best-matching ID between covered frames
  double mean_other_tracks = 0; // mean number of unmatched tracks per ground-truth frame
  double mean_cost = 0;         // mean 1-IoU or centre distance of the covering matches
  double mean_iou = 0;          // mean IoU of the covering matches (every metric)
  // Each loss (a covered frame followed by an uncovered visible one): the visible frames until
  // the target is covered again (-1: never again).
  std::vector<int> reacquire_frames;
};

SingleTargetResult evaluate_single_target(const SingleTargetGt& gt, const std::vector<MotRow>& hyp,
                                          const MatchOptions& o);

// Single-target ground truth as MOTChallenge rows (id 1, visible frames only).
std::vector<MotRow> single_target_to_mot(const SingleTargetGt& gt);

std::string format_mot(const ClearMotResult& r, const MatchOptions& o);
std::string format_single_target(const SingleTargetResult& r, const MatchOptions& o);

}  // namespace kestrel::app::eval
