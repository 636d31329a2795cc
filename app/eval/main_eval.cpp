// kestrel-eval: tracking metrics for MOTChallenge-format files (see app/eval/mot_metrics.h).
//   kestrel-eval --gt gt.txt --tracks tracks.txt [--iou 0.5 | --center-dist PX] [--single-target]
// Prints `key: value` lines on stdout. Exit 0 on success, 1 on an input error, 2 on a usage error.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "app/eval/mot_metrics.h"

namespace {

void usage(FILE* f) {
  std::fprintf(f,
               "usage: kestrel-eval --gt GT --tracks TRACKS [--iou T | --center-dist PX] [--single-target]\n"
               "  GT, TRACKS   MOTChallenge text: frame,id,bb_left,bb_top,bb_width,bb_height,conf,-1,-1,-1\n"
               "               (pixels, 1-based frames; gt rows with conf 0 are ignored)\n"
               "  --iou T          a track matches a ground-truth box when IoU >= T (default 0.5)\n"
               "  --center-dist PX ... when the box centres are at most PX pixels apart instead\n"
               "  --single-target  GT has one box per frame: UAV123 'x,y,w,h' lines (line n = frame n)\n"
               "                   or an 'idx,src_frame,x,y,w,h' CSV; NaN = target not visible.\n"
               "                   A box counts when its centre is inside the GT box or IoU >= 0.3\n"
               "                   (unless --iou or --center-dist is given). Reports coverage, mean IoU,\n"
               "                   longest covered run, ID changes, the dominant track ID and the\n"
               "                   visible frames to re-acquire after each loss (-1: never).\n");
}

bool parse_positive(const char* s, double& v) {
  char* end = nullptr;
  v = std::strtod(s, &end);
  return end != s && *end == '\0' && std::isfinite(v) && v > 0;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace kestrel::app::eval;
  std::string gt_path, tr_path;
  MatchOptions opt;
  bool single = false, iou_given = false, dist_given = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto need = [&](const char* what) -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "kestrel-eval: %s needs a value\n", what);
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--gt") {
      gt_path = need("--gt");
    } else if (a == "--tracks") {
      tr_path = need("--tracks");
    } else if (a == "--iou") {
      const char* v = need("--iou");
      if (!parse_positive(v, opt.iou_min) || opt.iou_min > 1) {
        std::fprintf(stderr, "kestrel-eval: --iou must be a number in (0, 1], got '%s'\n", v);
        return 2;
      }
      iou_given = true;
    } else if (a == "--center-dist") {
      const char* v = need("--center-dist");
      if (!parse_positive(v, opt.center_max_px)) {
        std::fprintf(stderr, "kestrel-eval: --center-dist must be a positive number of pixels, got '%s'\n", v);
        return 2;
      }
      opt.metric = MatchMetric::kCenterDistance;
      dist_given = true;
    } else if (a == "--single-target") {
      single = true;
    } else if (a == "-h" || a == "--help") {
      usage(stdout);
      return 0;
    } else {
      std::fprintf(stderr, "kestrel-eval: unknown argument '%s'\n", a.c_str());
      usage(stderr);
      return 2;
    }
  }
  if (gt_path.empty() || tr_path.empty()) {
    std::fprintf(stderr, "kestrel-eval: --gt and --tracks are required\n");
    usage(stderr);
    return 2;
  }
  if (iou_given && dist_given) {
    std::fprintf(stderr, "kestrel-eval: give either --iou or --center-dist, not both\n");
    return 2;
  }
  std::string err;
  std::vector<MotRow> tracks;
  if (!load_mot_file(tr_path, tracks, err, false)) {
    std::fprintf(stderr, "kestrel-eval: tracks %s\n", err.c_str());
    return 1;
  }
  if (single) {
    if (!iou_given && !dist_given) {
      opt.metric = MatchMetric::kCentreOrIou;
      opt.iou_min = 0.3;
    }
    SingleTargetGt gt;
    if (!load_single_target_gt(gt_path, gt, err)) {
      std::fprintf(stderr, "kestrel-eval: ground truth %s\n", err.c_str());
      return 1;
    }
    std::fputs(format_single_target(evaluate_single_target(gt, tracks, opt), opt).c_str(), stdout);
    return 0;
  }
  std::vector<MotRow> gt;
  if (!load_mot_file(gt_path, gt, err, true)) {
    std::fprintf(stderr, "kestrel-eval: ground truth %s\n", err.c_str());
    return 1;
  }
  std::fputs(format_mot(evaluate_mot(gt, tracks, opt), opt).c_str(), stdout);
  return 0;
}
