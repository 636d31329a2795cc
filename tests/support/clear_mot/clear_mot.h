// CLEAR-MOT metrics for tracker tests (Bernardin & Stiefelhagen, "Evaluating multiple object
// tracking performance: the CLEAR MOT metrics", 2008), for point targets in 2-D:
//   per frame, correspondences of the previous frame are kept while the distance stays below
//   the threshold; the remaining objects and hypotheses are matched by an optimal assignment
//   (Hungarian, total distance) among pairs closer than the threshold;
//   a mismatch (ID switch) is a match whose hypothesis differs from the object's last match;
//   a fragmentation is an object trajectory that becomes matched again after being unmatched;
//   MOTA = 1 - (misses + false positives + mismatches) / objects, MOTP = mean match distance.
// Also per object: frame of first appearance and of first match (time to a track), and per
// hypothesis ID: frames reported and frames matched (to count false tracks).
// Test-support code: uses the standard library freely (not for firmware).
#pragma once
#include <cstddef>
#include <cstdint>
#include <map>
#include <vector>

namespace kestrel::test {

struct MotPoint {
  std::uint32_t id = 0;
  double x = 0, y = 0;
};

struct MotSummary {
  std::size_t frames = 0;
  std::size_t objects = 0;          // sum over frames of ground-truth objects
  std::size_t matches = 0;
  std::size_t misses = 0;           // false negatives
  std::size_t false_positives = 0;
  std::size_t id_switches = 0;      // mismatches
  std::size_t fragmentations = 0;
  double mota = 1.0;
  double motp = 0.0;                // mean distance of matched pairs
};

class ClearMot {
 public:
  explicit ClearMot(double match_threshold) : threshold_(match_threshold) {}

  // One frame: the ground truth and the tracker's hypotheses (IDs unique within each list).
  void add_frame(const std::vector<MotPoint>& truth, const std::vector<MotPoint>& hypotheses);

  MotSummary summary() const;

  // Mean over objects that were ever matched of (first matched frame - first seen frame), in
  // frames; objects_never_matched() counts the others.
  double mean_frames_to_first_match() const;
  std::size_t objects_never_matched() const;
  // Hypothesis IDs matched in less than `min_fraction` of the frames they were reported in.
  std::size_t false_hypotheses(double min_fraction = 0.5) const;
  // Distinct hypothesis IDs that were ever matched to object `object_id`.
  std::size_t hypotheses_of_object(std::uint32_t object_id) const;
  // Hypothesis matched to `object_id` in the last frame (0 if none).
  std::uint32_t current_match(std::uint32_t object_id) const;

 private:
  struct ObjectState {
    std::size_t first_seen = 0;
    long first_matched = -1;
    std::uint32_t last_hyp = 0;    // last hypothesis it was matched to (0: never)
    bool matched_prev = false;     // matched in the previous frame it appeared in
    std::uint32_t prev_hyp = 0;    // hypothesis of the previous frame (0: none)
    std::vector<std::uint32_t> hyps;  // distinct hypotheses ever matched
  };
  struct HypState {
    std::size_t reported = 0;
    std::size_t matched = 0;
  };
  double threshold_;
  MotSummary s_;
  double dist_sum_ = 0.0;
  std::map<std::uint32_t, ObjectState> objects_;
  std::map<std::uint32_t, HypState> hyps_;
};

// Optimal assignment minimizing the total cost; cost[i][j] < 0 marks a forbidden pair.
// Returns for each row the assigned column or -1. Rows and columns may differ in number.
std::vector<int> hungarian_min_cost(const std::vector<std::vector<double>>& cost);

}  // namespace kestrel::test
