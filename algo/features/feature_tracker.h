// KLT feature tracker: Shi-Tomasi corners ("Good Features to Track", paper ref. [21]) tracked
// between consecutive frames by pyramidal Lucas-Kanade (refs. [22, 23]); the paper's "KLT
// Feature Tracker" block, written in-house so that the steady state never touches the heap.
//
// Per frame: the grey image is copied into the current half of two ping-pong pyramids
// (padded, border-replicated, [1 2 1]^2 / 16 decimation, allocated once at init), every live
// feature is tracked coarse-to-fine from the previous pyramid (the previous frame's pyramid is
// reused, never rebuilt) with an optional pixel-homography prior for the initial guess (e.g.
// the IMU rotation K R K^-1), checked forward-backward (on level 0 only where the track agrees
// with its neighbours' median flow, fb_gate_px), and dropped on failure. Then the image
// is split into a grid of cells and ONLY the cells holding fewer features than their share
// are searched for new Shi-Tomasi corners (minimum eigenvalue of the 3x3 structure tensor,
// 3x3 non-maximum suppression, minimum distance to every existing feature), emptiest cells
// first. Cells where no corner could be found sleep for a few frames before they are searched
// again. With the target reached, a small refresh sweep still searches a few poorly covered
// cells per frame, each corner found replacing a feature of the most populated cell.
// Feature IDs are uint32, assigned from a counter that only increases (never reused).
//
// LK detail: templates and window samples use bilinear interpolation with one weight set per
// window (the fractional offset is the same for every window pixel); template gradients are
// Scharr derivatives of the interpolated template; Gauss-Newton with OpenCV's oscillation
// halving. A kept feature's level-0 template (sampled by its backward track at its new position
// in the current pyramid) is cached per feature and reused, unchanged, by the next frame's forward
// track (same pyramid, same position). Fixed-point window arithmetic as in OpenCV's LK: 8-bit weights (sum 256) on 8-bit
// pixels in uint16 lanes, samples with 4 fractional bits, gradients in 1/32 grey/px, products
// summed in int32 (chunks proven overflow-free) then int64; the 2x2 solve is in float/double.
// Portable vector extensions (SSE2 on x86-64, NEON on ARM), bit-identical scalar fallback.
//
// Capacity: kMaxFeatures features, kMaxPyramidLevels levels, LK windows up to kMaxLkWindow,
// grids up to kMaxGridCells cells. Image size is fixed at init; another size is rejected.
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace kestrel::algo {

constexpr std::size_t kMaxFeatures = 2048;
constexpr int kMaxPyramidLevels = 6;
constexpr int kMaxLkWindow = 31;
constexpr int kMaxGridCells = 64 * 64;

enum class FeatureStatus : std::uint8_t {
  kOk,
  kInvalidParams,  // init: a parameter out of range
  kNotInitialized,
  kBadImage,       // empty, not CV_8UC1, or not the init size
  kBadPrior,       // prior homography not finite / singular (ignored: tracking still ran)
};

const char* to_string(FeatureStatus s);

struct FeatureTrackerParams {
  int width = 640;                // image size (fixed at init)
  int height = 480;
  int target_features = 500;      // features kept alive, <= kMaxFeatures
  int grid_cols = 16;             // replenish grid; each cell's share = ceil(target / cells)
  int grid_rows = 12;
  int lk_window = 11;             // LK window side, odd, 5..kMaxLkWindow
  int pyramid_levels = 4;         // levels including full resolution, 1..kMaxPyramidLevels
  int lk_max_iterations = 12;     // Gauss-Newton iterations per level
  float lk_epsilon_px = 0.02f;    // stop when the update is below this (level pixels)
  float lk_min_eigen = 2.0f;      // reject at level 0 when min eig of G/N < this, (grey/px)^2
  float lk_max_residual = 24.0f;  // reject when the mean |J - T| over the window exceeds this (grey)
  bool forward_backward = true;   // track back and compare
  float fb_threshold_px = 0.5f;   // forward-backward error limit, pixels
  // Full forward-backward only where the flow is locally inconsistent: a forward track whose
  // displacement is within fb_gate_px of the median displacement of the other features tracked in
  // its 3x3 grid cells (at least fb_gate_min_neighbours of them) is checked back on level 0 only,
  // from the exact inverse guess (1 template + 1-2 iterations instead of a full pyramid pass); the
  // others (moving targets, occlusion edges, slips) get the full backward track. 0: always full.
  float fb_gate_px = 0.5f;
  int fb_gate_min_neighbours = 6;
  int fb_levels = 0;              // pyramid levels of the backward track; <= 0 or >= levels: all. Fewer
                                  //   is cheaper but a weaker check
  float min_eigen = 6.0f;         // Shi-Tomasi: min eigenvalue of the 3x3 mean structure tensor, (grey/px)^2
  float min_distance_px = 8.0f;   // between a new corner and every existing feature
  int border_px = 8;              // no features closer than this to the image edge
  int cell_sleep_frames = 4;      // a cell that yielded too few corners is skipped this many frames
  // Densification (request_density): boosted cells get boost_factor x their share, a smaller
  // minimum distance, and may exceed target_features by up to boost_extra_features in total.
  int boost_factor = 4;
  float boost_min_distance_px = 4.0f;
  int boost_extra_features = 150;
  int boost_frames = 5;           // a request lasts this many frames
  // Features beyond target_features (left over from boosts) are pruned from over-full,
  // non-boosted cells, youngest first.
  // Refresh sweep: once target_features is reached nothing is detected any more, however long a
  // cell has been empty. Up to refresh_cells cells holding less than half their share are then
  // searched per frame anyway (round robin), each corner found replacing one feature of the most
  // populated full cell, so that a target entering (or moving again in) a poorly covered area
  // gets corners. 0: off.
  int refresh_cells = 2;
};

struct TrackedFeature {
  std::uint32_t id = 0;     // unique, never reused (starts at 1)
  std::uint16_t age = 0;    // frames tracked; 0 = detected in this frame (prev_px meaningless)
  Eigen::Vector2f prev_px = Eigen::Vector2f::Zero();  // position in frame k-1 (age >= 1)
  Eigen::Vector2f cur_px = Eigen::Vector2f::Zero();   // position in frame k
};

struct FeatureFrameStats {
  int tracked = 0;      // features carried over from k-1 and kept
  int lost = 0;         // features of k-1 that failed (any reason)
  int lost_fb = 0;      // ... of which by the forward-backward check
  int fb_short = 0;     // tracks checked back on level 0 only (fb_gate_px: consistent with neighbours)
  int detected = 0;     // new corners this frame
  int cells_searched = 0;
  int pruned = 0;       // boosted leftovers dropped to get back to the target, and refresh donors
  int refreshed = 0;    // corners added by the refresh sweep (beyond the target, paid by donors)
};

class FeatureTracker {
 public:
  FeatureTracker() = default;
  FeatureTracker(const FeatureTracker&) = delete;
  FeatureTracker& operator=(const FeatureTracker&) = delete;

  // Allocates every buffer (pyramids, scratch). The only call that may allocate.
  FeatureStatus init(const FeatureTrackerParams& p);
  // Tracks the live features into `grey` (CV_8UC1, init size; any step) and replenishes
  // empty cells. prior_px (optional) maps pixel positions of k-1 to k and seeds LK.
  // kBadImage leaves the state untouched. kBadPrior: the prior was ignored, tracking ran.
  FeatureStatus process(const cv::Mat& grey, const Eigen::Matrix3f* prior_px = nullptr);
  // Forget features and the previous frame (the next process() only detects). IDs continue.
  void reset();
  // Asks for denser features around px (radius in pixels) for the next boost_frames frames,
  // e.g. where moving features were seen, so that small targets carry enough features.
  void request_density(const Eigen::Vector2f& px, float radius_px);

  std::size_t size() const { return n_; }
  const TrackedFeature* features() const { return feats_.data(); }
  const TrackedFeature& operator[](std::size_t i) const { return feats_[i]; }
  const FeatureFrameStats& stats() const { return stats_; }
  const FeatureTrackerParams& params() const { return p_; }
  bool has_previous() const { return have_prev_; }
  int cell_of(const Eigen::Vector2f& px) const;  // grid cell index of a pixel position
  int cell_share() const { return cell_cap_; }
  int cell_count() const { return p_.grid_cols * p_.grid_rows; }

  struct Level {
    std::uint8_t* data = nullptr;  // pixel (0,0); rows/cols -pad..size+pad-1 are addressable
    int w = 0, h = 0, stride = 0;
  };
  const Level& level(int pyr, int l) const { return pyr_[pyr][l]; }
  int current_pyramid() const { return cur_; }

 private:
  void build_pyramid(const cv::Mat& grey, int which);
  // Coarse-to-fine LK of one point: template from pyramid a at p (level-0 px), searched in
  // pyramid b starting at guess q (level-0 px). Returns false on failure.
  // levels <= 0: all pyramid levels; else only the finest `levels` (the guess q is already close).
  // tmpl_in: level-0 template (T, Ix, Iy and structure sums) already computed at p from pyramid
  // a (used instead of sampling it again); tmpl_out: where to write this call's level-0 template.
  struct Tmpl {
    std::int16_t* T;
    std::int16_t* Ix;
    std::int16_t* Iy;
    std::int64_t* sums;  // i11, i12, i22
  };
  bool track_point(int a, int b, const Eigen::Vector2f& p, Eigen::Vector2f& q, int levels = 0,
                   const Tmpl* tmpl_in = nullptr, const Tmpl* tmpl_out = nullptr) const;
  Tmpl tmpl_of_slot(std::uint16_t s);
  void replenish();
  void link_cells();
  void prune_excess();
  int detect_in_cell(int c, int need, float min_d2);  // Shi-Tomasi corners added to cell c; returns how many
  int thinning_victim(int c) const;                   // most redundant feature of cell c (closest pair, younger)
  int donor_cell() const;                             // full cell paying for a refresh corner, -1: none
  void compact_dropped();
  bool far_from_features(float x, float y, float min_d2) const;

  FeatureTrackerParams p_{};
  bool initialized_ = false;
  bool have_prev_ = false;
  int cur_ = 0;  // pyramid holding the current frame
  int pad_ = 0;
  std::vector<std::uint8_t> pyr_storage_[2];
  Level pyr_[2][kMaxPyramidLevels]{};

  std::array<TrackedFeature, kMaxFeatures> feats_{};
  std::size_t n_ = 0;
  std::uint32_t next_id_ = 1;
  FeatureFrameStats stats_{};

  int cell_w_ = 0, cell_h_ = 0, cell_cap_ = 0;
  int rotate_ = 0;  // first cell searched this frame (fair filling)
  int refresh_rotate_ = 0;  // next cell of the refresh sweep
  std::array<std::uint16_t, kMaxGridCells> cell_count_{};
  std::array<std::uint8_t, kMaxGridCells> cell_sleep_{};
  std::array<std::uint8_t, kMaxGridCells> cell_boost_{};
  std::array<std::uint8_t, kMaxGridCells> searched_{};  // cell searched in this frame's replenish
  // Features linked per cell (rebuilt per frame, extended as corners are added), for the
  // min-distance test: head_[cell] -> next_[i] -> ... -> -1.
  std::array<std::int16_t, kMaxGridCells> head_{};
  std::array<std::int16_t, kMaxFeatures> next_{};
  std::array<std::uint8_t, kMaxFeatures> drop_{};
  // Tracking scratch: forward results and their status (0 lost, 1 tracked) before compaction.
  std::array<Eigen::Vector2f, kMaxFeatures> fwd_{};
  std::array<std::uint8_t, kMaxFeatures> fwd_ok_{};
  // Level-0 template cache. The backward track of a kept feature sampled its level-0 template at
  // its new position q in the current pyramid; next frame, that pyramid is the previous one and q
  // the feature's position, so the forward track's level-0 template is the same one (same pixels,
  // same position, same weights): it is kept per feature instead of being sampled again.
  // Feature i owns slot_[i]; slot_ stays a permutation of 0..kMaxFeatures-1 (compactions move the
  // slots of dropped features behind the kept ones). Slots >= tmpl_slots_ are never cached.
  std::array<std::uint16_t, kMaxFeatures> slot_{};
  std::array<std::uint8_t, kMaxFeatures> tmpl_valid_{};  // per slot
  std::size_t tmpl_slots_ = 0, tmpl_len_ = 0;             // slots, int16 per plane
  std::vector<std::int16_t> tmpl_store_;                  // tmpl_slots_ x 3 planes of tmpl_len_
  std::vector<std::int64_t> tmpl_sums_;                   // tmpl_slots_ x 3
  std::array<std::uint16_t, kMaxFeatures> freed_{};       // compaction scratch (freed slots)

  // Detection scratch (one cell): gradient products and responses.
  std::vector<float> scratch_;
  struct Candidate {
    float score;
    std::int16_t x, y;
  };
  std::vector<Candidate> cand_;  // capacity fixed at init (cell area); never grown
  std::vector<std::uint8_t> flags_;  // non-maximum suppression flags of one cell row, sized at init
  std::vector<std::uint16_t> row16_;  // pyramid decimation row (width + pad), sized at init
};

}  // namespace kestrel::algo
