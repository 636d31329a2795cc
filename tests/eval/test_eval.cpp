// Evaluation metrics on hand-made tiny sequences whose CLEAR-MOT / IDF1 / coverage figures are
// derived by hand in the comments; the Hungarian solver against brute force; parsers; the CLI.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <numeric>
#include <random>
#include <string>
#include <sys/wait.h>

#include <catch2/catch.hpp>

#include "app/eval/hungarian.h"
#include "app/eval/mot_metrics.h"

using namespace kestrel::app::eval;

namespace {
MotRow row(int f, int id, double x, double y, double w = 10, double h = 10) { return MotRow{f, id, {x, y, w, h}, 1}; }

std::string tmp_path(const std::string& name) { return "/tmp/kestrel_test_eval_" + name; }
void write(const std::string& p, const std::string& text) {
  std::ofstream f(p, std::ios::binary);
  f << text;
}
int run(const std::string& cmd) {
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}
}  // namespace

TEST_CASE("hungarian matches brute force on random matrices", "[eval]") {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(0, 10);
  for (int trial = 0; trial < 200; ++trial) {
    const std::size_t r = 1 + rng() % 5, c = 1 + rng() % 5;
    std::vector<double> m(r * c);
    for (double& v : m) v = (rng() % 4 == 0) ? kForbidden : u(rng);
    const std::vector<int> a = hungarian(m, r, c);
    // result is a valid partial injection of size min(r, c)
    std::vector<int> used(c, 0);
    double got = 0;
    int n = 0;
    for (std::size_t i = 0; i < r; ++i)
      if (a[i] >= 0) {
        REQUIRE(a[i] < static_cast<int>(c));
        REQUIRE(used[static_cast<std::size_t>(a[i])]++ == 0);
        got += m[i * c + static_cast<std::size_t>(a[i])];
        ++n;
      }
    REQUIRE(n == static_cast<int>(std::min(r, c)));
    // brute force over permutations of the larger side
    double best = 1e300;
    if (r <= c) {
      std::vector<int> p(c);
      std::iota(p.begin(), p.end(), 0);
      do {
        double s = 0;
        for (std::size_t i = 0; i < r; ++i) s += m[i * c + static_cast<std::size_t>(p[i])];
        best = std::min(best, s);
      } while (std::next_permutation(p.begin(), p.end()));
    } else {
      std::vector<int> p(r);
      std::iota(p.begin(), p.end(), 0);
      do {
        double s = 0;
        for (std::size_t j = 0; j < c; ++j) s += m[static_cast<std::size_t>(p[j]) * c + j];
        best = std::min(best, s);
      } while (std::next_permutation(p.begin(), p.end()));
    }
    REQUIRE(got == Approx(best).epsilon(1e-12));
  }
}

TEST_CASE("iou and centre distance", "[eval]") {
  REQUIRE(iou({0, 0, 10, 10}, {0, 0, 10, 10}) == Approx(1.0));
  REQUIRE(iou({0, 0, 10, 10}, {5, 0, 10, 10}) == Approx(50.0 / 150.0));
  REQUIRE(iou({0, 0, 10, 10}, {20, 0, 10, 10}) == 0.0);
  REQUIRE(center_distance({0, 0, 10, 10}, {3, 4, 10, 10}) == Approx(5.0));
}

TEST_CASE("perfect tracking of two objects", "[eval]") {
  std::vector<MotRow> gt, hyp;
  for (int f = 1; f <= 3; ++f) {
    gt.push_back(row(f, 1, 0, 0));
    gt.push_back(row(f, 2, 50, 0));
    hyp.push_back(row(f, 7, 0, 0));
    hyp.push_back(row(f, 9, 50, 0));
  }
  const ClearMotResult r = evaluate_mot(gt, hyp, {});
  REQUIRE(r.matches == 6);
  REQUIRE(r.false_positives == 0);
  REQUIRE(r.misses == 0);
  REQUIRE(r.id_switches == 0);
  REQUIRE(r.mota == Approx(1.0));
  REQUIRE(r.motp == Approx(1.0));
  REQUIRE(r.idf1 == Approx(1.0));
  REQUIRE(r.id_map.at(1) == 7);
  REQUIRE(r.id_map.at(2) == 9);
  REQUIRE(r.mostly_tracked == 2);
}

TEST_CASE("one ID switch", "[eval]") {
  // gt 1 in frames 1..4; track 10 covers 1-2, track 11 covers 3-4.
  // CLEAR: 4 matches, 1 switch (frame 3), MOTA = 1 - 1/4 = 0.75.
  // IDF1: gt 1 -> 10 (or 11), IDTP 2, IDFP 2, IDFN 2 -> 2*2 / (4 + 2 + 2) = 0.5.
  std::vector<MotRow> gt, hyp;
  for (int f = 1; f <= 4; ++f) {
    gt.push_back(row(f, 1, 0, 0));
    hyp.push_back(row(f, f <= 2 ? 10 : 11, 1, 0));
  }
  const ClearMotResult r = evaluate_mot(gt, hyp, {});
  REQUIRE(r.matches == 4);
  REQUIRE(r.id_switches == 1);
  REQUIRE(r.fragmentations == 0);
  REQUIRE(r.mota == Approx(0.75));
  REQUIRE(r.motp == Approx(90.0 / 110.0));  // 9x10 overlap over 110 union
  REQUIRE(r.idtp == 2);
  REQUIRE(r.idfp == 2);
  REQUIRE(r.idfn == 2);
  REQUIRE(r.idf1 == Approx(0.5));
}

TEST_CASE("one false positive and one miss", "[eval]") {
  // gt 1 in frames 1..3; track 10 in frames 1 and 3 only; track 20 far away in frame 2.
  // CLEAR: TP 2, FN 1, FP 1, IDSW 0, FRAG 1 -> MOTA = 1 - 2/3.
  // IDF1: IDTP 2, IDFP 1 (track 20), IDFN 1 -> 4 / 6.
  std::vector<MotRow> gt{row(1, 1, 0, 0), row(2, 1, 0, 0), row(3, 1, 0, 0)};
  std::vector<MotRow> hyp{row(1, 10, 0, 0), row(2, 20, 200, 200), row(3, 10, 0, 0)};
  const ClearMotResult r = evaluate_mot(gt, hyp, {});
  REQUIRE(r.matches == 2);
  REQUIRE(r.misses == 1);
  REQUIRE(r.false_positives == 1);
  REQUIRE(r.id_switches == 0);
  REQUIRE(r.fragmentations == 1);
  REQUIRE(r.mota == Approx(1.0 - 2.0 / 3.0));
  REQUIRE(r.idf1 == Approx(4.0 / 6.0));
  REQUIRE(r.partially_tracked == 1);  // tracked 2/3: between 20 % and 80 %
  REQUIRE(r.mostly_tracked == 0);
}

TEST_CASE("previous matches are kept while valid (MOT rule)", "[eval]") {
  // Frame 2: track 10 still overlaps gt 1 with IoU 0.6 >= 0.5, track 20 fits better (IoU 1):
  // the MOT rule keeps 10 (no switch) and counts 20 as a false positive.
  std::vector<MotRow> gt{row(1, 1, 0, 0), row(2, 1, 0, 0)};
  // shift 2.5 px of a 10 px box: overlap 7.5*10 = 75, union 125 -> IoU 0.6
  std::vector<MotRow> hyp{row(1, 10, 0, 0), row(2, 10, 2.5, 0), row(2, 20, 0, 0)};
  const ClearMotResult r = evaluate_mot(gt, hyp, {});
  REQUIRE(r.id_switches == 0);
  REQUIRE(r.false_positives == 1);
  REQUIRE(r.matches == 2);
  REQUIRE(r.motp == Approx((1.0 + 0.6) / 2.0));
  // With a stricter threshold the old pair is no longer valid: 20 takes over -> one switch.
  MatchOptions strict;
  strict.iou_min = 0.7;
  const ClearMotResult s = evaluate_mot(gt, hyp, strict);
  REQUIRE(s.id_switches == 1);
  REQUIRE(s.false_positives == 1);
}

TEST_CASE("assignment is optimal, not greedy (centre distance)", "[eval]") {
  // Centres: gt A at x=5, gt B at x=15; track P at x=9, track Q at x=0 (boxes 10 wide).
  // Greedy takes A-P (4 px) and then B-Q (15 px > 12) fails; the optimum is A-Q (5) + B-P (6).
  MatchOptions o;
  o.metric = MatchMetric::kCenterDistance;
  o.center_max_px = 12;
  std::vector<MotRow> gt{row(1, 1, 0, 0), row(1, 2, 10, 0)};
  std::vector<MotRow> hyp{row(1, 30, 4, 0), row(1, 40, -5, 0)};
  const ClearMotResult r = evaluate_mot(gt, hyp, o);
  REQUIRE(r.matches == 2);
  REQUIRE(r.misses == 0);
  REQUIRE(r.motp == Approx(5.5));
  REQUIRE(r.id_map.at(1) == 40);
  REQUIRE(r.id_map.at(2) == 30);
  // The same boxes under IoU >= 0.5 do not match at all (best, A-P: IoU = 6/14 < 0.5).
  const ClearMotResult q = evaluate_mot(gt, hyp, {});
  REQUIRE(q.matches == 0);
  REQUIRE(q.mota == Approx(1.0 - 4.0 / 2.0));
}

TEST_CASE("fragmentations count tracked -> missed transitions inside the tracked span", "[eval]") {
  // pattern T M T M T M (misses at the end do not fragment): FRAG = 2
  std::vector<MotRow> gt, hyp;
  for (int f = 1; f <= 6; ++f) {
    gt.push_back(row(f, 1, 0, 0));
    if (f % 2 == 1) hyp.push_back(row(f, 5, 0, 0));
  }
  const ClearMotResult r = evaluate_mot(gt, hyp, {});
  REQUIRE(r.fragmentations == 2);
  REQUIRE(r.misses == 3);
  REQUIRE(r.id_switches == 0);
}

TEST_CASE("single-target coverage, runs and dominant ID", "[eval]") {
  // 6 frames, frame 4 not visible. Track 5 covers 1-3, track 7 covers 5, nothing in 6.
  // visible 5, covered 4 (0.8); the run 1,2,3,(4 invisible),5 = 4; dominant 5 with 3/5 frames.
  SingleTargetGt gt;
  std::string err;
  REQUIRE(parse_single_target_gt("0,0,10,10\n0,0,10,10\n0,0,10,10\nNaN,NaN,NaN,NaN\n0,0,10,10\n0,0,10,10\n", "t",
                                 gt, err));
  REQUIRE(gt.frame.size() == 6);
  std::vector<MotRow> hyp{row(1, 5, 0, 0), row(2, 5, 1, 0), row(3, 5, 0, 1), row(4, 5, 0, 0),
                          row(5, 7, 0, 0), row(6, 7, 100, 100), row(2, 9, 300, 300)};
  const SingleTargetResult r = evaluate_single_target(gt, hyp, {});
  REQUIRE(r.visible_frames == 5);
  REQUIRE(r.covered_frames == 4);
  REQUIRE(r.coverage == Approx(0.8));
  REQUIRE(r.longest_run == 4);
  REQUIRE(r.dominant_id == 5);
  REQUIRE(r.dominant_frames == 3);
  REQUIRE(r.one_id_covers_most);
  REQUIRE(r.distinct_ids == 2);
  REQUIRE(r.id_changes == 1);
  // others: f2 one extra (9), f4 (invisible) one, f6 one unmatched -> 3 over 6 frames
  REQUIRE(r.mean_other_tracks == Approx(0.5));
  // A miss breaks the run: drop frame 2's track 5 -> runs 1 and 3,5 -> longest 2
  hyp.erase(hyp.begin() + 1);
  const SingleTargetResult s = evaluate_single_target(gt, hyp, {});
  REQUIRE(s.longest_run == 2);
  REQUIRE(s.covered_frames == 3);
  REQUIRE_FALSE(s.one_id_covers_most);  // 2 of 5
}

TEST_CASE("parsers: formats and errors", "[eval]") {
  std::string err;
  SingleTargetGt gt;
  REQUIRE(parse_single_target_gt("idx,src_frame,x,y,w,h\n3,5,1,2,3,4\n4,6,nan,nan,nan,nan\n", "c", gt, err));
  REQUIRE(gt.frame == std::vector<int>{3, 4});
  REQUIRE(gt.visible == std::vector<bool>{true, false});
  REQUIRE(gt.box[0].w == 3);
  REQUIRE(parse_single_target_gt("1\t2\t3\t4\n", "tabs", gt, err));
  REQUIRE_FALSE(parse_single_target_gt("1,2,3\n", "bad", gt, err));
  REQUIRE(err.find("line 1") != std::string::npos);
  REQUIRE_FALSE(parse_single_target_gt("", "empty", gt, err));
  REQUIRE_FALSE(parse_single_target_gt("1,1,1,2,3,4\n1,1,1,2,3,4\n", "dup", gt, err));

  std::vector<MotRow> rows;
  REQUIRE(parse_mot_text("1,1,10,20,30,40,1,-1,-1,-1\n\n2,1,11,20,30,40,0,-1,-1,-1\n", "gt", rows, err, true));
  REQUIRE(rows.size() == 1);  // the conf 0 row is MOTChallenge's ignore flag in ground truth
  REQUIRE(parse_mot_text("1,1,10,20,30,40,0,-1,-1,-1\n", "tr", rows, err, false));
  REQUIRE(rows.size() == 1);  // tracker rows always count
  REQUIRE_FALSE(parse_mot_text("1,1,10,20,30\n", "short", rows, err, false));
  REQUIRE_FALSE(parse_mot_text("0,1,10,20,30,40\n", "frame0", rows, err, false));
  REQUIRE(err.find("1-based") != std::string::npos);
  REQUIRE_FALSE(parse_mot_text("1,1,10,abc,30,40\n", "junk", rows, err, false));
  REQUIRE(err.find("'junk' line 1") != std::string::npos);
  REQUIRE_FALSE(parse_mot_text("1,1,10,20,-3,40\n", "neg", rows, err, false));
  REQUIRE_FALSE(load_mot_file("/nonexistent/kestrel.txt", rows, err, false));
  REQUIRE(err.find("cannot open") != std::string::npos);
}

TEST_CASE("the shared UAV123 ground truth parses", "[eval]") {
  SingleTargetGt gt;
  std::string err;
  const std::string p = KESTREL_SHARED_DIR "/data/real/uav123_car14/gt_y4m_640x360.csv";
  if (!std::ifstream(p)) {
    WARN("shared data not present: " << p);
    return;
  }
  REQUIRE(load_single_target_gt(p, gt, err));
  REQUIRE(gt.frame.size() == 120);
  REQUIRE(gt.frame.front() == 1);
  REQUIRE(gt.frame.back() == 120);
  // the ground truth against itself covers every visible frame
  const SingleTargetResult r = evaluate_single_target(gt, single_target_to_mot(gt), {});
  REQUIRE(r.coverage == Approx(1.0));
  REQUIRE(r.visible_frames > 0);
}

TEST_CASE("kestrel-eval command line", "[eval]") {
  const std::string prefix = KESTREL_EXE_PREFIX;
  const std::string exe = (prefix.empty() ? "" : prefix + " ") + KESTREL_EVAL_EXE;
  const std::string g = tmp_path("gt.txt"), t = tmp_path("tr.txt"), bad = tmp_path("bad.txt"), out = tmp_path("out.txt");
  write(g, "1,1,0,0,10,10,1,-1,-1,-1\n2,1,0,0,10,10,1,-1,-1,-1\n");
  write(t, "1,3,0,0,10,10,1,-1,-1,-1\n2,4,0,0,10,10,1,-1,-1,-1\n");
  write(bad, "1,3,0,0\n");
  REQUIRE(run(exe + " --gt " + g + " --tracks " + t + " > " + out) == 0);
  std::ifstream f(out);
  const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  REQUIRE(text.find("id_switches: 1") != std::string::npos);
  REQUIRE(text.find("MOTA: 0.5000") != std::string::npos);
  REQUIRE(run(exe + " --gt " + g + " --tracks " + t + " --center-dist 3 > /dev/null") == 0);
  REQUIRE(run(exe + " --gt " + g + " --tracks " + bad + " 2>/dev/null") == 1);
  REQUIRE(run(exe + " --gt /nonexistent --tracks " + t + " 2>/dev/null") == 1);
  REQUIRE(run(exe + " --gt " + g + " 2>/dev/null") == 2);
  REQUIRE(run(exe + " --gt " + g + " --tracks " + t + " --iou 1.5 2>/dev/null") == 2);
  REQUIRE(run(exe + " --gt " + g + " --tracks " + t + " --single-target > " + out + " 2>/dev/null") == 1);  // 10 fields
  std::remove(g.c_str());
  std::remove(t.c_str());
  std::remove(bad.c_str());
  std::remove(out.c_str());
}
