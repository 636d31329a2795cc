#include "algo/mtt/tracker.h"

#include <Eigen/LU>
#include <Eigen/Cholesky>
#include <algorithm>
#include <bit>
#include <cmath>

#include "algo/mtt/kalman.h"

namespace kestrel::algo::mtt {

namespace {

bool finite_pos(double v) { return std::isfinite(v) && v > 0.0; }

template <typename T>
bool clamp_param(T& v, T lo, T hi) {
  const T c = std::clamp(v, lo, hi);
  const bool changed = c != v;
  v = c;
  return changed;
}

bool box_finite(const Box& b) {
  return std::isfinite(b.x0) && std::isfinite(b.y0) && std::isfinite(b.x1) && std::isfinite(b.y1);
}

std::uint64_t window_mask(std::size_t n) { return n >= 64 ? ~0ull : ((1ull << n) - 1ull); }

}  // namespace

Tracker::Tracker(const TrackerParams& params) : p_(params), window_(kMaxWindowScans) {
  bool bad = false;
  bad |= clamp_param<std::size_t>(p_.window_scans, 2, kMaxWindowScans);
  bad |= clamp_param<std::size_t>(p_.max_tracks, 1, kMaxBank);
  bad |= clamp_param<std::size_t>(p_.ransac_iterations, 1, 100000);
  bad |= clamp_param<std::size_t>(p_.min_init_score, 2, p_.window_scans);
  bad |= clamp_param<std::size_t>(p_.early_stop_score, p_.min_init_score, kMaxWindowScans + 1);
  bad |= clamp_param<std::size_t>(p_.max_init_per_scan, 0, kMaxInitPerScan);
  auto fix = [&bad](double& v, double def) {
    if (!finite_pos(v)) {
      v = def;
      bad = true;
    }
  };
  const TrackerParams d{};
  fix(p_.process_noise, d.process_noise);
  fix(p_.init_gate, d.init_gate);
  fix(p_.init_cov_scale, d.init_cov_scale);
  fix(p_.init_max_chi2_per_dof, d.init_max_chi2_per_dof);
  fix(p_.max_speed, d.max_speed);
  fix(p_.init_vel_var, d.init_vel_var);
  fix(p_.gate, d.gate);
  fix(p_.track_timeout_s, d.track_timeout_s);
  fix(p_.merge_gate, d.merge_gate);
  if (!(std::isfinite(p_.maneuver_max_q_scale) && p_.maneuver_max_q_scale >= 1.0)) { p_.maneuver_max_q_scale = d.maneuver_max_q_scale; bad = true; }
  if (!(std::isfinite(p_.merge_starved_s) && p_.merge_starved_s >= 0.0)) { p_.merge_starved_s = d.merge_starved_s; bad = true; }
  if (!(std::isfinite(p_.partial_var_scale) && p_.partial_var_scale >= 0.0)) { p_.partial_var_scale = d.partial_var_scale; bad = true; }
  if (!(p_.extent_shrink_alpha > 0.0 && p_.extent_shrink_alpha <= 1.0)) { p_.extent_shrink_alpha = d.extent_shrink_alpha; bad = true; }
  if (!(std::isfinite(p_.birth_meas_vel_var) && p_.birth_meas_vel_var >= 0.0)) { p_.birth_meas_vel_var = d.birth_meas_vel_var; bad = true; }
  if (!(std::isfinite(p_.designated_max_area) && p_.designated_max_area > 0.0)) { p_.designated_max_area = d.designated_max_area; bad = true; }
  if (!(std::isfinite(p_.designated_consume_scale) && p_.designated_consume_scale > 0.0)) { p_.designated_consume_scale = d.designated_consume_scale; bad = true; }
  if (!(std::isfinite(p_.meas_var_floor) && p_.meas_var_floor >= 0.0)) { p_.meas_var_floor = d.meas_var_floor; bad = true; }
  if (!(p_.good_inlier_ratio >= 0.0 && p_.good_inlier_ratio <= 1.0)) { p_.good_inlier_ratio = d.good_inlier_ratio; bad = true; }
  if (!(p_.keep_inlier_ratio >= 0.0 && p_.keep_inlier_ratio <= p_.good_inlier_ratio)) { p_.keep_inlier_ratio = p_.good_inlier_ratio; bad = true; }
  if (!(std::isfinite(p_.good_max_coast_s) && p_.good_max_coast_s >= 0.0)) { p_.good_max_coast_s = d.good_max_coast_s; bad = true; }
  if (!(std::isfinite(p_.good_min_age_s) && p_.good_min_age_s >= 0.0)) { p_.good_min_age_s = d.good_min_age_s; bad = true; }
  if (!finite_pos(p_.stationary_pos_var)) { p_.stationary_pos_var = d.stationary_pos_var; bad = true; }
  if (!(std::isfinite(p_.rating_lifetime_weight) && p_.rating_lifetime_weight >= 0.0)) { p_.rating_lifetime_weight = d.rating_lifetime_weight; bad = true; }
  if (!(std::isfinite(p_.no_motion_pos_var) && p_.no_motion_pos_var >= 0.0)) { p_.no_motion_pos_var = d.no_motion_pos_var; bad = true; }
  if (!(std::isfinite(p_.no_motion_vel_var) && p_.no_motion_vel_var >= 0.0)) { p_.no_motion_vel_var = d.no_motion_vel_var; bad = true; }
  if (!(p_.fov_min.allFinite() && p_.fov_max.allFinite() && (p_.fov_max - p_.fov_min).minCoeff() > 0.0f) ||
      !std::isfinite(p_.fov_margin)) {
    p_.fov_min = d.fov_min;
    p_.fov_max = d.fov_max;
    p_.fov_margin = d.fov_margin;
    bad = true;
  }
  config_status_ = bad ? Status::kInvalidParams : Status::kOk;
  window_.reset(p_.window_scans);  // in place: a temporary window would be a 65 KB stack frame
  rng_.reseed(p_.seed);
}

void Tracker::reset() {
  window_.clear();
  bank_.clear();
  meas_.clear();
  have_last_ = false;
  last_t_ns_ = 0;
  rng_.reseed(p_.seed);
  // next_id_ is kept: IDs are never reused, not even across a reset.
}

double Tracker::inlier_ratio(const Track& t) const {
  const std::size_t n = std::min<std::size_t>(p_.window_scans, std::max<std::uint32_t>(t.scans_alive, 1));
  return static_cast<double>(std::popcount(t.hits & window_mask(n))) / static_cast<double>(n);
}

double Tracker::rating(const Track& t, std::int64_t now_ns) const {
  const double age_s = static_cast<double>(now_ns - t.t_birth_ns) * 1e-9;
  return static_cast<double>(std::popcount(t.hits & window_mask(p_.window_scans))) +
         p_.rating_lifetime_weight * std::clamp(age_s, 0.0, 1.0);
}

void Tracker::transform_bank(const Eigen::Matrix3d& H) {
  std::size_t lost = bank_.erase_if([&](Track& t) {
    if (!transform_state(H, t.x, t.P)) return true;
    // The box: its corners through eq. 10, then their bounding box; its reference point too.
    const Vec2 c[4] = {{t.box.x0, t.box.y0}, {t.box.x1, t.box.y0}, {t.box.x0, t.box.y1}, {t.box.x1, t.box.y1}};
    Vec2 lo(1e300, 1e300), hi(-1e300, -1e300);
    bool ok = true;
    for (const Vec2& e : c) {
      Vec2 q;
      if (!transform_point(H, e, q)) { ok = false; break; }
      lo = lo.cwiseMin(q);
      hi = hi.cwiseMax(q);
    }
    Vec2 ref;
    if (ok && transform_point(H, t.box_ref, ref)) {
      t.box = Box{static_cast<float>(lo.x()), static_cast<float>(lo.y()), static_cast<float>(hi.x()), static_cast<float>(hi.y())};
      t.box_ref = ref;
    } else {
      t.box = Box{};
      t.box_ref = t.x.segment<2>(0);
    }
    return false;
  });
  stats_.dropped_by_transform += lost;
}

void Tracker::coast_bank() {
  for (Track& t : bank_) {
    t.P(0, 0) += p_.no_motion_pos_var;
    t.P(1, 1) += p_.no_motion_pos_var;
    t.P(2, 2) += p_.no_motion_vel_var;
    t.P(3, 3) += p_.no_motion_vel_var;
  }
}

void Tracker::birth_velocity(Track& t, const ScanMeas& m) const {
  if (!(p_.birth_meas_vel_var > 0.0) || !m.vel_ok) return;
  (void)kf_update_velocity(t.x, t.P, m.vel, Mat2::Identity() * p_.birth_meas_vel_var);
}

void Tracker::assign(Track& t, const ScanMeas& m, std::int64_t t_ns, double nis) {
  const double r = std::min(nis, 1e3) / 2.0;
  t.q_scale = std::clamp(r * r, 1.0, p_.maneuver_max_q_scale);
  t.t_update_ns = t_ns;
  t.t_stationary_ns = 0;
  t.hits |= 1ull;
  t.box = m.box;
  t.box_ref = t.x.segment<2>(0);
  t.meas_vel = m.vel;
  t.meas_vel_ok = m.vel_ok;
  const Vec2 size(static_cast<double>(m.box.x1 - m.box.x0), static_cast<double>(m.box.y1 - m.box.y0));
  if (size.allFinite() && size.minCoeff() >= 0.0) {
    if (!t.extent_ok) {
      t.extent = size;
      t.extent_ok = true;
    } else {
      for (int k = 0; k < 2; ++k)
        t.extent[k] = size[k] >= t.extent[k] ? size[k] : t.extent[k] + p_.extent_shrink_alpha * (size[k] - t.extent[k]);
    }
  }
}

Mat2 Tracker::meas_cov(const Track& t, const ScanMeas& m) const {
  if (!(p_.partial_var_scale > 0.0) || !t.extent_ok) return m.R;
  Mat2 R = m.R;
  const double w = std::max(0.0, t.extent.x() - static_cast<double>(m.box.x1 - m.box.x0));
  const double h = std::max(0.0, t.extent.y() - static_cast<double>(m.box.y1 - m.box.y0));
  R(0, 0) += p_.partial_var_scale * w * w;
  R(1, 1) += p_.partial_var_scale * h * h;
  return R;
}

int Tracker::find_id(std::uint32_t id) const {
  if (id == 0) return -1;
  for (std::size_t i = 0; i < bank_.size(); ++i)
    if (bank_[i].id == id) return static_cast<int>(i);
  return -1;
}

bool Tracker::fits_designated(const Track& t, const ScanMeas& m) const {
  if (t.id == 0 || t.id != designated_id_) return true;
  if (designated_box_ == nullptr) return false;
  const Box& b = *designated_box_;
  const double a = static_cast<double>(m.box.x1 - m.box.x0) * static_cast<double>(m.box.y1 - m.box.y0);
  return m.z.x() >= b.x0 && m.z.x() <= b.x1 && m.z.y() >= b.y0 && m.z.y() <= b.y1 &&
         a <= p_.designated_max_area * static_cast<double>(b.width()) * static_cast<double>(b.height());
}

void Tracker::associate_gnn(std::int64_t t_ns) {
  const std::size_t rows = bank_.size(), cols = meas_.size();
  if (rows == 0 || cols == 0) return;
  (void)gnn_.reset(rows, cols);  // sizes are within the capacities by construction
  for (std::size_t i = 0; i < rows; ++i) {
    for (std::size_t j = 0; j < cols; ++j) {
      if (!fits_designated(bank_[i], meas_[j])) continue;
      Vec2 nu;
      Mat2 S;
      kf_innovation(bank_[i].x, bank_[i].P, meas_[j].z, meas_cov(bank_[i], meas_[j]), nu, S);
      const double d2 = mahalanobis2(nu, S);
      if (d2 <= p_.gate) gnn_.set(i, j, d2);
    }
  }
  (void)gnn_.solve(p_.gate);
  for (std::size_t i = 0; i < rows; ++i) {
    const int j = gnn_.result(i);
    if (j < 0) continue;
    ScanMeas& m = meas_[static_cast<std::size_t>(j)];
    m.used = true;  // associated: no longer free for initialization
    Vec2 nu;
    Mat2 S;
    const Mat2 R = meas_cov(bank_[i], m);
    kf_innovation(bank_[i].x, bank_[i].P, m.z, R, nu, S);
    const double nis = mahalanobis2(nu, S);
    if (kf_update(bank_[i].x, bank_[i].P, m.z, R)) assign(bank_[i], m, t_ns, nis);
  }
}

bool Tracker::initialize(std::int64_t t_ns, bool& bank_full) {
  Hypothesis h;
  if (!ransac_.find(window_, p_, rng_, h, stats_.ransac_hypotheses)) return false;
  // Filter the hypothesis through its inliers, oldest first (inliers are sorted by age).
  const InlierRef oldest = h.inliers[h.n_inliers - 1];
  const WindowScan& so = window_.scan(oldest.age);
  Track tr;
  tr.x.setZero();
  tr.x.segment<2>(0) = so.pos(oldest.index);
  tr.x.segment<2>(2) = h.theta.segment<2>(2);
  tr.P.setZero();
  tr.P.topLeftCorner<2, 2>() = so.cov(oldest.index);
  tr.P(2, 2) = tr.P(3, 3) = p_.init_vel_var;
  std::int64_t t_prev = so.t_ns;
  for (std::size_t k = h.n_inliers - 1; k-- > 0;) {
    const WindowScan& s = window_.scan(h.inliers[k].age);
    kf_predict(tr.x, tr.P, static_cast<double>(s.t_ns - t_prev) * 1e-9, p_.process_noise);
    (void)kf_update(tr.x, tr.P, s.pos(h.inliers[k].index), s.cov(h.inliers[k].index));
    t_prev = s.t_ns;
  }
  const std::size_t cur = h.inliers[0].index;  // inliers[0] is of the current scan
  birth_velocity(tr, meas_[cur]);
  tr.t_birth_ns = so.t_ns;
  tr.t_update_ns = t_ns;
  tr.hits = 0;
  for (std::size_t k = 0; k < h.n_inliers; ++k) {
    tr.hits |= 1ull << h.inliers[k].age;
    window_.scan(h.inliers[k].age).mark_used(h.inliers[k].index);
  }
  tr.scans_alive = static_cast<std::uint32_t>(oldest.age) + 1u;
  meas_[cur].used = true;
  tr.box = meas_[cur].box;
  tr.box_ref = tr.x.segment<2>(0);
  tr.meas_vel = meas_[cur].vel;
  tr.meas_vel_ok = meas_[cur].vel_ok;
  if (!tr.x.allFinite() || !tr.P.allFinite()) return true;  // consumed, but nothing admitted

  if (bank_.size() < p_.max_tracks) {
    (void)bank_.push_back(tr);
    ++stats_.tracks_born;
    return true;
  }
  bank_full = true;
  std::size_t worst = 0;
  double worst_rating = 1e300;
  for (std::size_t i = 0; i < bank_.size(); ++i) {
    if (bank_[i].id != 0 && bank_[i].id == designated_id_) continue;  // the user's target stays
    const double r = rating(bank_[i], t_ns);
    if (r < worst_rating) {
      worst_rating = r;
      worst = i;
    }
  }
  if (worst_rating < 1e300 && rating(tr, t_ns) > worst_rating) {
    bank_[worst] = tr;
    ++stats_.tracks_pruned;
    ++stats_.tracks_born;
  } else {
    ++stats_.births_refused;
  }
  return true;
}

void Tracker::manage(std::int64_t t_ns) {
  // Remove stale, diverged and out-of-view tracks.
  const Vec2 lo = (p_.fov_min.array() - p_.fov_margin).cast<double>();
  const Vec2 hi = (p_.fov_max.array() + p_.fov_margin).cast<double>();
  const auto timeout_ns = static_cast<std::int64_t>(p_.track_timeout_s * 1e9);
  bank_.erase_if([&](const Track& t) {
    if (!t.x.allFinite() || !t.P.allFinite() || t.P.topLeftCorner<2, 2>().trace() > 1.0) {
      ++stats_.tracks_timed_out;
      return true;
    }
    if (t_ns - std::max(t.t_update_ns, t.t_stationary_ns) > timeout_ns) {
      ++stats_.tracks_timed_out;
      return true;
    }
    const Vec2 p = t.x.segment<2>(0);
    if ((p.array() < lo.array()).any() || (p.array() > hi.array()).any()) {
      ++stats_.tracks_left_fov;
      return true;
    }
    return false;
  });

  // Merge tracks that describe the same target: [p v] difference within merge_gate (chi2, 4 dof).
  for (std::size_t i = 0; i < bank_.size(); ++i) {
    for (std::size_t j = i + 1; j < bank_.size();) {
      const Eigen::Vector4d d = bank_[i].x.head<4>() - bank_[j].x.head<4>();
      const Eigen::Matrix4d S = bank_[i].P.topLeftCorner<4, 4>() + bank_[j].P.topLeftCorner<4, 4>();
      Eigen::LDLT<Eigen::Matrix4d> ldlt(S);
      const double d2 = ldlt.info() == Eigen::Success ? d.dot(ldlt.solve(d)) : 1e300;
      const std::int64_t starved_ns =
          t_ns - std::min(bank_[i].t_update_ns, bank_[j].t_update_ns);  // longer of the two gaps
      const bool starved = static_cast<double>(starved_ns) * 1e-9 >= p_.merge_starved_s;
      if (!(d2 < p_.merge_gate) || !starved) {
        ++j;
        continue;
      }
      // Survivor: the track with an ID (the older ID), else the higher rating.
      const Track& a = bank_[i];
      const Track& b = bank_[j];
      bool keep_i;
      if (designated_id_ != 0 && (a.id == designated_id_ || b.id == designated_id_)) keep_i = a.id == designated_id_;
      else if (a.id != 0 && b.id != 0) keep_i = a.id < b.id;
      else if (a.id != 0 || b.id != 0) keep_i = a.id != 0;
      else keep_i = rating(a, t_ns) >= rating(b, t_ns);
      Track merged = keep_i ? a : b;
      const Track& other = keep_i ? b : a;
      merged.hits |= other.hits;
      merged.t_birth_ns = std::min(a.t_birth_ns, b.t_birth_ns);
      merged.scans_alive = std::max(a.scans_alive, b.scans_alive);
      if (other.t_update_ns > merged.t_update_ns) {
        merged.t_update_ns = other.t_update_ns;
        merged.box = other.box;
        merged.box_ref = other.box_ref;
        merged.meas_vel = other.meas_vel;  // the velocity of that same measurement
        merged.meas_vel_ok = other.meas_vel_ok;
        merged.extent = other.extent;
        merged.extent_ok = other.extent_ok;
      }
      bank_[i] = merged;
      (void)bank_.erase(j);
      ++stats_.tracks_merged;
      j = i + 1;  // bank_[i] changed: compare it again with every later track
    }
  }

  // Good tracks get an ID once (never reused); an ID'd track is reported good while its ratio
  // stays above keep_inlier_ratio.
  for (Track& t : bank_) {
    const double ratio = inlier_ratio(t);
    const double age_s = static_cast<double>(t_ns - t.t_birth_ns) * 1e-9;
    const bool fresh =
        static_cast<double>(t_ns - std::max(t.t_update_ns, t.t_stationary_ns)) * 1e-9 <= p_.good_max_coast_s;
    if (t.id == 0) {
      if (fresh && ratio >= p_.good_inlier_ratio && age_s >= p_.good_min_age_s) {
        t.id = next_id_++;
        ++stats_.ids_issued;
        t.good = true;
      }
    } else {
      t.good = fresh && ratio >= p_.keep_inlier_ratio;
    }
  }
}

void Tracker::report(std::int64_t t_ns, TrackList& out) const {
  out.t_ns = t_ns;
  out.tracks.clear();
  for (const Track& t : bank_) {
    TrackReport* r = out.tracks.append();
    if (r == nullptr) break;  // TrackList holds kMaxTracks == kMaxBank
    r->id = t.id;
    r->good = t.good;
    r->pos = t.x.segment<2>(0).cast<float>();
    r->vel = t.x.segment<2>(2).cast<float>();
    r->cov = t.P.topLeftCorner<4, 4>().cast<float>();
    const Vec2 shift = t.x.segment<2>(0) - t.box_ref;
    r->box = Box{t.box.x0 + static_cast<float>(shift.x()), t.box.y0 + static_cast<float>(shift.y()),
                 t.box.x1 + static_cast<float>(shift.x()), t.box.y1 + static_cast<float>(shift.y())};
    r->inlier_ratio = static_cast<float>(inlier_ratio(t));
    r->age_s = static_cast<float>(static_cast<double>(t_ns - t.t_birth_ns) * 1e-9);
    r->since_update_s = static_cast<float>(static_cast<double>(t_ns - t.t_update_ns) * 1e-9);
    // The measurement's own velocity, only in the scan it was associated in.
    r->meas_vel_valid = t.meas_vel_ok && t.t_update_ns == t_ns;
    r->meas_vel = r->meas_vel_valid ? Eigen::Vector2f(t.meas_vel.cast<float>()) : Eigen::Vector2f::Zero();
    r->stationary = t.t_stationary_ns > t.t_update_ns &&
                    static_cast<double>(t_ns - t.t_stationary_ns) * 1e-9 <= p_.good_max_coast_s;
  }
}

bool Tracker::hold_stationary(std::uint32_t id, const Eigen::Vector2f& pos, TrackList& out) {
  if (id == 0 || !have_last_ || !pos.allFinite()) return false;
  for (Track& t : bank_) {
    if (t.id != id) continue;
    t.x.segment<2>(0) = pos.cast<double>();
    t.x.tail<4>().setZero();
    t.P.topRightCorner<2, 4>().setZero();
    t.P.bottomLeftCorner<4, 2>().setZero();
    t.P.bottomRightCorner<4, 4>().setZero();
    t.P(2, 2) = t.P(3, 3) = p_.init_vel_var;
    t.P(0, 1) = t.P(1, 0) = 0.0;
    t.P(0, 0) = std::min(t.P(0, 0), p_.stationary_pos_var);
    t.P(1, 1) = std::min(t.P(1, 1), p_.stationary_pos_var);
    t.t_stationary_ns = last_t_ns_;
    t.hits |= 1ull;
    t.good = true;
    report(last_t_ns_, out);
    return true;
  }
  return false;
}

std::uint32_t Tracker::designate(const Measurement& m, std::int64_t t_ns, TrackList& out) {
  if (!m.pos.allFinite() || !m.cov.allFinite() || !box_finite(m.box)) return 0;
  if (!have_last_) {  // the first scan is the designation's
    last_t_ns_ = t_ns;
    have_last_ = true;
  }
  Track tr;
  tr.x.setZero();
  tr.x.segment<2>(0) = m.pos.cast<double>();
  tr.P.setZero();
  tr.P.topLeftCorner<2, 2>() = m.cov.cast<double>() + Mat2::Identity() * p_.meas_var_floor;
  tr.P(2, 2) = tr.P(3, 3) = p_.init_vel_var;
  tr.t_birth_ns = last_t_ns_;
  tr.t_update_ns = last_t_ns_;
  tr.hits = 1ull;
  tr.scans_alive = 1;
  tr.box = m.box;
  tr.box_ref = tr.x.segment<2>(0);
  tr.extent = Vec2(static_cast<double>(m.box.x1 - m.box.x0), static_cast<double>(m.box.y1 - m.box.y0));
  tr.extent_ok = tr.extent.minCoeff() >= 0.0;
  tr.id = next_id_++;
  tr.good = true;
  ++stats_.ids_issued;
  ++stats_.tracks_born;
  if (bank_.size() >= p_.max_tracks) {
    // Room for it: the lowest-rated track goes.
    std::size_t worst = 0;
    double worst_rating = 1e300;
    for (std::size_t i = 0; i < bank_.size(); ++i) {
      const double r = rating(bank_[i], last_t_ns_);
      if (r < worst_rating) {
        worst_rating = r;
        worst = i;
      }
    }
    (void)bank_.erase(worst);
    ++stats_.tracks_pruned;
  }
  (void)bank_.push_back(tr);
  designated_id_ = tr.id;
  report(last_t_ns_, out);
  return tr.id;
}

bool Tracker::set_designated(std::uint32_t id) {
  if (find_id(id) < 0) return false;
  designated_id_ = id;
  return true;
}

Status Tracker::step(const MeasurementScan& scan, const FrameMotion& motion, TrackList& out, const Measurement* designated) {
  const std::int64_t t_ns = scan.t_ns;
  if (have_last_ && t_ns <= last_t_ns_) {
    ++stats_.time_not_increasing;
    report(last_t_ns_, out);
    return Status::kTimeNotIncreasing;
  }
  bool rejected = false, no_motion = false, bank_full = false;

  // 1-2. Move window and tracks to the current frame, then predict the tracks to t_ns.
  if (have_last_) {
    const bool usable = motion.valid && homography_usable(motion.H);
    if (usable) {
      const Eigen::Matrix3d H = motion.H / motion.H(2, 2);
      stats_.dropped_by_transform += window_.transform(H);
      transform_bank(H);
    } else {
      no_motion = true;
      ++stats_.no_motion_frames;
      window_.inflate(p_.no_motion_pos_var);
      coast_bank();
    }
    const double dt_s = static_cast<double>(t_ns - last_t_ns_) * 1e-9;
    for (Track& t : bank_) {
      kf_predict(t.x, t.P, dt_s, p_.process_noise * t.q_scale);
      t.hits <<= 1u;
      t.scans_alive = std::min<std::uint32_t>(t.scans_alive + 1u, 64u);
    }
  }

  // Sanitize the scan: NaN/inf positions, non-finite or non-positive-definite covariances.
  meas_.clear();
  for (const Measurement& m : scan.z) {
    const Mat2 R = m.cov.cast<double>() + Mat2::Identity() * p_.meas_var_floor;
    const double det = R(0, 0) * R(1, 1) - R(0, 1) * R(1, 0);
    if (!m.pos.allFinite() || !R.allFinite() || !(det > 0.0) || !(R(0, 0) > 0.0)) {
      ++stats_.rejected_measurements;
      rejected = true;
      continue;
    }
    ScanMeas* s = meas_.append();
    if (s == nullptr) break;  // scan.z has the same capacity
    s->z = m.pos.cast<double>();
    s->R = 0.5 * (R + R.transpose());
    s->box = box_finite(m.box) ? m.box : Box{m.pos.x(), m.pos.y(), m.pos.x(), m.pos.y()};
    s->vel_ok = m.vel_valid && m.vel.allFinite();
    s->vel = s->vel_ok ? Vec2(m.vel.cast<double>()) : Vec2::Zero();
    s->used = false;
  }

  // 3. Associate and update; the designated track by its appearance measurement when given.
  const int d = find_id(designated_id_);
  if (d < 0) designated_id_ = 0;  // its track is gone (the designation waits for a new one)
  const bool aided = d >= 0 && designated != nullptr && designated->pos.allFinite() && designated->cov.allFinite() &&
                     box_finite(designated->box);
  designated_box_ = aided ? &designated->box : nullptr;
  associate_gnn(t_ns);
  if (aided) {
    Track& t = bank_[static_cast<std::size_t>(d)];
    ScanMeas am;
    am.z = designated->pos.cast<double>();
    am.R = designated->cov.cast<double>() + Mat2::Identity() * p_.meas_var_floor;
    am.R = 0.5 * (am.R + am.R.transpose());
    am.box = designated->box;
    Vec2 nu;
    Mat2 S;
    kf_innovation(t.x, t.P, am.z, am.R, nu, S);
    const double nis = mahalanobis2(nu, S);
    if (kf_update(t.x, t.P, am.z, am.R)) assign(t, am, t_ns, nis);
    // The target's own motion measurements are its: not free to start another track.
    const Eigen::Vector2f c = designated->box.center();
    const float hw = 0.5f * static_cast<float>(p_.designated_consume_scale) * designated->box.width();
    const float hh = 0.5f * static_cast<float>(p_.designated_consume_scale) * designated->box.height();
    for (ScanMeas& m : meas_)
      if (std::abs(static_cast<float>(m.z.x()) - c.x()) <= hw && std::abs(static_cast<float>(m.z.y()) - c.y()) <= hh) m.used = true;
  }
  designated_box_ = nullptr;

  // 4. Store the scan in the window (associated measurements flagged used).
  (void)window_.push_scan(t_ns);
  WindowScan& ws = window_.scan(0);
  for (std::size_t j = 0; j < meas_.size(); ++j) {
    (void)ws.set(j, meas_[j].z, meas_[j].R);
    ws.used[j] = meas_[j].used ? 1 : 0;
    if (!meas_[j].used) ++ws.n_free;
  }
  ws.n = static_cast<std::uint32_t>(meas_.size());

  // 5. New tracks from the free measurements.
  for (std::size_t k = 0; k < p_.max_init_per_scan; ++k) {
    if (!initialize(t_ns, bank_full)) break;
  }

  // 6. Bank management, IDs, report.
  manage(t_ns);
  last_t_ns_ = t_ns;
  have_last_ = true;
  ++stats_.scans;
  report(t_ns, out);
  if (rejected) return Status::kRejectedMeasurements;
  if (no_motion) return Status::kNoMotion;
  if (bank_full) return Status::kBankFull;
  return Status::kOk;
}

}  // namespace kestrel::algo::mtt
