// The CLEAR-MOT helper (tests/support/clear_mot) on hand-derived cases. Every expected value is
// computed by hand in the comments from the definitions (Bernardin & Stiefelhagen 2008):
//   MOTA = 1 - (misses + false positives + ID switches) / objects, MOTP = mean matched distance;
//   a match needs distance < threshold; last frame's correspondences are kept while valid.
#include <catch2/catch.hpp>

#include "tests/support/clear_mot/clear_mot.h"

using kestrel::test::ClearMot;
using kestrel::test::MotPoint;
using kestrel::test::MotSummary;

TEST_CASE("CLEAR-MOT: a miss, a false positive and a fragmentation", "[mtt][clearmot]") {
  ClearMot mot(0.1);
  // Objects 1 at (0,0) and 2 at (1,0) in 3 frames; hypotheses 10 and 20 (and 30, a false one).
  // F1: 10 at d 0.01 from 1, 20 at d 0.02 from 2 -> 2 matches.
  mot.add_frame({{1, 0, 0}, {2, 1, 0}}, {{10, 0.01, 0}, {20, 1.0, 0.02}});
  // F2: 10 at d 0.03; 20 absent -> object 2 missed; 30 at (0.5,0.5) matches nothing -> FP.
  mot.add_frame({{1, 0, 0}, {2, 1, 0}}, {{10, 0, 0.03}, {30, 0.5, 0.5}});
  // F3: 10 at d 0; 20 back at d 0.04 -> object 2 matched again after a gap: 1 fragmentation.
  mot.add_frame({{1, 0, 0}, {2, 1, 0}}, {{10, 0, 0}, {20, 1.04, 0}});
  const MotSummary s = mot.summary();
  CHECK(s.frames == 3);
  CHECK(s.objects == 6);
  CHECK(s.matches == 5);
  CHECK(s.misses == 1);
  CHECK(s.false_positives == 1);
  CHECK(s.id_switches == 0);  // object 2 came back to the same hypothesis 20
  CHECK(s.fragmentations == 1);
  // MOTA = 1 - (1 + 1 + 0) / 6 = 2/3; MOTP = (0.01 + 0.02 + 0.03 + 0 + 0.04) / 5 = 0.02.
  CHECK(s.mota == Approx(2.0 / 3.0));
  CHECK(s.motp == Approx(0.02));
  CHECK(mot.hypotheses_of_object(2) == 1);
  // Hypothesis 30: reported once, never matched -> false; 10 and 20 always matched.
  CHECK(mot.false_hypotheses(0.5) == 1);
  CHECK(mot.mean_frames_to_first_match() == Approx(0.0));
}

TEST_CASE("CLEAR-MOT: an ID switch, and a kept correspondence beats a closer hypothesis", "[mtt][clearmot]") {
  ClearMot mot(0.1);
  // Object 1 at (0,0). F1: hypothesis 5 at d 0.01 -> match.
  mot.add_frame({{1, 0, 0}}, {{5, 0, 0.01}});
  // F2: 5 gone, 6 at d 0.02 -> match to a different hypothesis: 1 ID switch (no fragmentation,
  // the object was matched in the previous frame).
  mot.add_frame({{1, 0, 0}}, {{6, 0, 0.02}});
  CHECK(mot.current_match(1) == 6);
  // F3: 5 at d 0 and 6 at d 0.05: the correspondence 1-6 is still valid (0.05 < 0.1) and is
  // kept, so no switch back; 5 is a false positive.
  mot.add_frame({{1, 0, 0}}, {{5, 0, 0}, {6, 0, 0.05}});
  const MotSummary s = mot.summary();
  CHECK(s.objects == 3);
  CHECK(s.matches == 3);
  CHECK(s.misses == 0);
  CHECK(s.id_switches == 1);
  CHECK(s.false_positives == 1);
  CHECK(s.fragmentations == 0);
  // MOTA = 1 - (0 + 1 + 1) / 3 = 1/3; MOTP = (0.01 + 0.02 + 0.05) / 3 = 0.08 / 3.
  CHECK(s.mota == Approx(1.0 / 3.0));
  CHECK(s.motp == Approx(0.08 / 3.0));
  CHECK(mot.current_match(1) == 6);
  CHECK(mot.hypotheses_of_object(1) == 2);
}

TEST_CASE("CLEAR-MOT: optimal assignment maximizes matches where greedy would not", "[mtt][clearmot]") {
  ClearMot mot(0.15);
  // Objects 1 at (0,0), 2 at (0.2,0); hypotheses a=7 at (0.09,0) [d 0.09 to 1, 0.11 to 2] and
  // b=8 at (-0.12,0) [d 0.12 to 1, 0.32 to 2: out of gate]. Greedy nearest (1-a) leaves 2
  // unmatched; the optimal assignment is 1-b, 2-a: 2 matches, MOTP = (0.12 + 0.11) / 2 = 0.115.
  mot.add_frame({{1, 0, 0}, {2, 0.2, 0}}, {{7, 0.09, 0}, {8, -0.12, 0}});
  const MotSummary s = mot.summary();
  CHECK(s.matches == 2);
  CHECK(s.misses == 0);
  CHECK(s.false_positives == 0);
  CHECK(s.mota == Approx(1.0));
  CHECK(s.motp == Approx(0.115));
  CHECK(mot.current_match(1) == 8);
  CHECK(mot.current_match(2) == 7);
}

TEST_CASE("CLEAR-MOT: threshold is strict, MOTA can be negative, time to first match", "[mtt][clearmot]") {
  ClearMot mot(0.1);
  // F1: object 1 at (0,0), hypothesis 3 at exactly d 0.1 -> not a match: 1 miss + 1 FP.
  mot.add_frame({{1, 0, 0}}, {{3, 0.1, 0}});
  CHECK(mot.summary().mota == Approx(1.0 - 2.0 / 1.0));  // -1
  // F2: 3 at d 0.2 again unmatched (miss + FP). F3: 3 at d 0.05 -> first match in frame index 2,
  // object first seen in frame 0: 2 frames to first match. No fragmentation: the first match.
  mot.add_frame({{1, 0, 0}}, {{3, 0.2, 0}});
  mot.add_frame({{1, 0, 0}}, {{3, 0.05, 0}});
  // F4: object 2 appears and is never matched; hypothesis 3 still on object 1 (d 0).
  mot.add_frame({{1, 0, 0}, {2, 0.5, 0.5}}, {{3, 0, 0}});
  const MotSummary s = mot.summary();
  CHECK(s.objects == 5);
  CHECK(s.matches == 2);
  CHECK(s.misses == 3);           // F1, F2 (object 1) and F4 (object 2)
  CHECK(s.false_positives == 2);  // F1, F2
  CHECK(s.fragmentations == 0);
  // MOTA = 1 - (3 + 2 + 0) / 5 = 0; MOTP = (0.05 + 0) / 2 = 0.025.
  CHECK(s.mota == Approx(0.0).margin(1e-12));
  CHECK(s.motp == Approx(0.025));
  CHECK(mot.mean_frames_to_first_match() == Approx(2.0));  // only object 1 was ever matched
  CHECK(mot.objects_never_matched() == 1);
  // Hypothesis 3: reported 4 times, matched 2 -> not false at 0.5, false at 0.75.
  CHECK(mot.false_hypotheses(0.5) == 0);
  CHECK(mot.false_hypotheses(0.75) == 1);
}

TEST_CASE("CLEAR-MOT: an object absent for a while keeps its last hypothesis for the switch count", "[mtt][clearmot]") {
  ClearMot mot(0.1);
  mot.add_frame({{1, 0, 0}}, {{4, 0, 0}});  // matched to 4
  mot.add_frame({}, {});                      // object not in the ground truth: no miss
  mot.add_frame({{1, 0, 0}}, {{9, 0, 0}});  // re-appears matched to 9: an ID switch
  const MotSummary s = mot.summary();
  CHECK(s.objects == 2);
  CHECK(s.misses == 0);
  CHECK(s.id_switches == 1);
  CHECK(s.fragmentations == 0);  // never unmatched while present
  // MOTA = 1 - (0 + 0 + 1) / 2 = 0.5, MOTP = 0.
  CHECK(s.mota == Approx(0.5));
  CHECK(s.motp == Approx(0.0).margin(1e-15));
}
