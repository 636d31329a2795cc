#include "hal/sim/world.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace kestrel::hal::sim {
namespace {
constexpr double kPi = 3.14159265358979323846;

double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }
Eigen::Vector2d perp(const Eigen::Vector2d& d) { return {-d.y(), d.x()}; }

// One value-noise octave: a coarse random grid resized (bicubic) to the texture size, added.
void add_octave(cv::Mat& acc, double cell_texels, double amp, SimRng& rng) {
  const int n = acc.rows;
  const int g = std::max(2, static_cast<int>(std::ceil(n / cell_texels)) + 1);
  cv::Mat grid(g, g, CV_32F);
  for (int r = 0; r < g; ++r) {
    float* p = grid.ptr<float>(r);
    for (int c = 0; c < g; ++c) p[c] = static_cast<float>(rng.uniform(-1, 1));
  }
  cv::Mat up;
  cv::resize(grid, up, acc.size(), 0, 0, cv::INTER_CUBIC);
  cv::scaleAdd(up, amp, acc, acc);
}
}  // namespace

void GroundBox::corners(std::array<Eigen::Vector3d, 8>& c) const {
  const double cy = std::cos(yaw_rad), sy = std::sin(yaw_rad);
  const Eigen::Vector2d u(cy, sy), w(-sy, cy);
  const double hl = 0.5 * length_m, hw = 0.5 * width_m;
  const Eigen::Vector2d xy[4] = {center_ne + hl * u + hw * w, center_ne + hl * u - hw * w,
                                 center_ne - hl * u - hw * w, center_ne - hl * u + hw * w};
  for (int i = 0; i < 4; ++i) {
    c[static_cast<std::size_t>(i)] = Eigen::Vector3d(xy[i].x(), xy[i].y(), base_d_m);
    c[static_cast<std::size_t>(i + 4)] = Eigen::Vector3d(xy[i].x(), xy[i].y(), base_d_m - height_m);
  }
}

double GroundBox::ray_hit(const Eigen::Vector3d& p, const Eigen::Vector3d& d, double t_max) const {
  const double cy = std::cos(yaw_rad), sy = std::sin(yaw_rad);
  const Eigen::Vector3d rel = p - Eigen::Vector3d(center_ne.x(), center_ne.y(), base_d_m - 0.5 * height_m);
  const double po[3] = {cy * rel.x() + sy * rel.y(), -sy * rel.x() + cy * rel.y(), rel.z()};
  const double dl[3] = {cy * d.x() + sy * d.y(), -sy * d.x() + cy * d.y(), d.z()};
  const double half[3] = {0.5 * length_m, 0.5 * width_m, 0.5 * height_m};
  double t0 = 0, t1 = t_max;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(dl[k]) < 1e-12) {
      if (std::abs(po[k]) > half[k]) return -1;
      continue;
    }
    double a = (-half[k] - po[k]) / dl[k], b = (half[k] - po[k]) / dl[k];
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
    if (t0 > t1) return -1;
  }
  return t0;
}

WorldStatus World::build(const WorldConfig& cfg) {
  cfg_ = cfg;
  followed_ = -1;
  if (!(cfg.ground_size_m > 10) || !(cfg.texel_m > 0.005) || cfg.ground_size_m / cfg.texel_m > 8192 ||
      !(cfg.texture_contrast >= 0)) {
    return WorldStatus::kBadConfig;
  }
  SimRng rng(cfg.seed, 101);
  const int n = static_cast<int>(std::lround(cfg.ground_size_m / cfg.texel_m));
  const double t = cfg.texel_m;
  // Coarse octaves (1.2 m .. 25 m) on a 1/8 grid, upsampled once (bilinear: they are smooth);
  // fine octaves (0.22 m, 0.5 m: a few texels, so no aliasing) at full resolution.
  const int nc = std::max(8, n / 8);
  cv::Mat coarse(nc, nc, CV_32F, cv::Scalar(0));
  const double coarse_m[] = {1.2, 3.0, 8.0, 25.0};
  const double coarse_a[] = {0.6, 0.5, 0.45, 0.35};
  for (int k = 0; k < 4; ++k) add_octave(coarse, std::max(2.0, coarse_m[k] / (t * n / nc)), coarse_a[k], rng);
  cv::Mat acc;
  cv::resize(coarse, acc, cv::Size(n, n), 0, 0, cv::INTER_LINEAR);
  add_octave(acc, std::max(2.0, 0.22 / t), 0.45, rng);
  add_octave(acc, std::max(2.0, 0.5 / t), 0.55, rng);
  // Patches (soil, bushes, gravel): random filled ellipses and rotated rectangles.
  cv::Mat patch(n, n, CV_32F, cv::Scalar(0));
  const int patches = static_cast<int>(cfg.ground_size_m * cfg.ground_size_m / 60.0);
  for (int i = 0; i < patches; ++i) {
    const cv::Point c(static_cast<int>(rng.below(static_cast<std::uint32_t>(n))),
                      static_cast<int>(rng.below(static_cast<std::uint32_t>(n))));
    const double size_m = 0.3 + 2.5 * rng.uniform() * rng.uniform();
    const int a = std::max(2, static_cast<int>(size_m / t));
    const int b = std::max(2, static_cast<int>(size_m * rng.uniform(0.3, 1.0) / t));
    const double v = rng.uniform(-1.2, 1.2);
    if (rng.chance(0.5)) {
      cv::ellipse(patch, c, cv::Size(a, b), rng.uniform(0, 180), 0, 360, cv::Scalar(v), cv::FILLED, cv::LINE_8);
    } else {
      cv::RotatedRect rr(cv::Point2f(static_cast<float>(c.x), static_cast<float>(c.y)),
                         cv::Size2f(static_cast<float>(a), static_cast<float>(b)), static_cast<float>(rng.uniform(0, 180)));
      cv::Point2f pts[4];
      rr.points(pts);
      cv::Point ip[4];
      for (int k = 0; k < 4; ++k) ip[k] = cv::Point(static_cast<int>(pts[k].x), static_cast<int>(pts[k].y));
      cv::fillConvexPoly(patch, ip, 4, cv::Scalar(v), cv::LINE_8);
    }
  }
  // A few tracks / paths across the field (long straight edges).
  for (int i = 0; i < 6; ++i) {
    const cv::Point a(static_cast<int>(rng.below(static_cast<std::uint32_t>(n))), 0);
    const cv::Point b(static_cast<int>(rng.below(static_cast<std::uint32_t>(n))), n - 1);
    const int w = std::max(2, static_cast<int>(rng.uniform(1.0, 3.0) / t));
    if (i % 2 == 0) cv::line(patch, a, b, cv::Scalar(rng.uniform(-1.0, 1.0)), w, cv::LINE_8);
    else cv::line(patch, cv::Point(a.y, a.x), cv::Point(b.y, b.x), cv::Scalar(rng.uniform(-1.0, 1.0)), w, cv::LINE_8);
  }
  acc += patch;
  cv::GaussianBlur(acc, acc, cv::Size(0, 0), 0.8);
  cv::Scalar mean, stdev;
  cv::meanStdDev(acc, mean, stdev);
  const double s = stdev[0] > 1e-9 ? 38.0 * cfg.texture_contrast / stdev[0] : 0.0;
  acc.convertTo(texture_, CV_8U, s, 118.0 - s * mean[0]);

  for (std::size_t i = 0; i < cfg.structures.size(); ++i) {
    const auto& st = cfg.structures[i];
    if (!std::isfinite(st.north_m) || !std::isfinite(st.east_m) || !(st.length_m > 0) || !(st.width_m > 0) ||
        !(st.height_m > 0)) {
      return WorldStatus::kBadConfig;
    }
  }
  for (std::size_t i = 0; i < cfg.targets.size(); ++i) {
    const auto& tc = cfg.targets[i];
    if (!(tc.length_m > 0) || !(tc.width_m > 0) || !(tc.height_m > 0) || !(tc.route.speed_m_s >= 0) ||
        !(tc.route.accel_m_s2 > 0) || !(tc.route.fillet_m >= 0)) {
      return WorldStatus::kBadConfig;
    }
    if (tc.followed && followed_ < 0) followed_ = static_cast<int>(i);
    const WorldStatus st = compile_route(i, rng);
    if (st != WorldStatus::kOk) return st;
    TargetState& ts = targets_[i];
    ts = TargetState{};
    Eigen::Vector2d p, tan;
    route_point(i, 0, p, tan);
    ts.pos_ne = p;
    ts.heading_rad = std::atan2(tan.y(), tan.x());
    ts.next_stop = 0;
  }
  return WorldStatus::kOk;
}

WorldStatus World::compile_route(std::size_t i, SimRng& rng) {
  const RouteConfig& rc = cfg_.targets[i].route;
  auto& segs = routes_[i];
  auto& stops = stops_[i];
  segs.clear();
  stops.clear();
  rt::StaticVector<Eigen::Vector2d, kMaxWaypoints> pts;
  const Eigen::Vector2d c(rc.center_n_m, rc.center_e_m);
  const double ch = std::cos(rc.heading_rad), sh = std::sin(rc.heading_rad);
  const Eigen::Vector2d u(ch, sh), w(-sh, ch);
  bool closed = rc.loop;
  switch (rc.kind) {
    case RouteKind::kStatic:
      closed_[i] = false;
      return WorldStatus::kOk;
    case RouteKind::kSquare: {
      const double h = 0.5 * rc.size_m;
      (void)pts.push_back(c - h * u - h * w);
      (void)pts.push_back(c + h * u - h * w);
      (void)pts.push_back(c + h * u + h * w);
      (void)pts.push_back(c - h * u + h * w);
      break;
    }
    case RouteKind::kFigure8: {
      constexpr int kN = 40;
      for (int k = 0; k < kN; ++k) {
        const double a = 2 * kPi * k / kN;
        (void)pts.push_back(c + 0.5 * rc.size_m * std::sin(a) * u + 0.25 * rc.size_m * std::sin(2 * a) * w);
      }
      closed = true;
      break;
    }
    case RouteKind::kWaypoints:
      for (const auto& p : rc.waypoints) (void)pts.push_back(p);
      break;
    case RouteKind::kRandom: {
      const std::uint32_t m = std::clamp<std::uint32_t>(rc.random_points, 2, kMaxWaypoints);
      Eigen::Vector2d last = c;
      for (std::uint32_t k = 0; k < m; ++k) {
        Eigen::Vector2d p;
        int tries = 0;
        do {
          // One draw per statement (a call's argument order is unspecified and differs between
          // x86-64 and aarch64 GCC); y first keeps the routes these seeds have always made.
          const double dy = rng.uniform(-0.5, 0.5);
          p = c + Eigen::Vector2d(rng.uniform(-0.5, 0.5), dy) * rc.size_m;
        } while (k > 0 && (p - last).norm() < 0.3 * rc.size_m && ++tries < 50);
        (void)pts.push_back(p);
        last = p;
      }
      break;
    }
    case RouteKind::kLine:
      (void)pts.push_back(c);
      (void)pts.push_back(c + rc.size_m * u);
      closed = false;
      break;
  }
  closed_[i] = closed;
  const std::size_t n = pts.size();
  if (n < 2) return WorldStatus::kBadConfig;
  for (std::size_t k = 0; k < n; ++k) {
    if (!pts[k].allFinite()) return WorldStatus::kBadConfig;
    if (closed || k + 1 < n) {
      if ((pts[(k + 1) % n] - pts[k]).norm() < 1e-3) return WorldStatus::kBadConfig;
    }
  }
  // Corner k: tangent points in/out and the arc between them.
  struct Corner {
    Eigen::Vector2d tin, tout;
    RouteSegment arc;
    bool has_arc = false;
  };
  std::array<Corner, kMaxWaypoints> corners{};
  for (std::size_t k = 0; k < n; ++k) {
    Corner& cr = corners[k];
    cr.tin = cr.tout = pts[k];
    const bool interior = closed || (k > 0 && k + 1 < n);
    if (!interior) continue;
    const Eigen::Vector2d prev = pts[(k + n - 1) % n], next = pts[(k + 1) % n];
    const Eigen::Vector2d din = (pts[k] - prev).normalized(), dout = (next - pts[k]).normalized();
    const double phi = std::acos(std::clamp(din.dot(dout), -1.0, 1.0));
    if (phi < 1e-3 || rc.fillet_m <= 0) continue;
    double tdist = rc.fillet_m * std::tan(0.5 * phi);
    tdist = std::min(tdist, 0.45 * std::min((pts[k] - prev).norm(), (next - pts[k]).norm()));
    const double r = tdist / std::tan(0.5 * phi);
    const double sgn = cross2(din, dout) > 0 ? 1.0 : -1.0;
    cr.tin = pts[k] - tdist * din;
    cr.tout = pts[k] + tdist * dout;
    cr.arc.arc = true;
    cr.arc.a = cr.tin + sgn * r * perp(din);
    cr.arc.radius = r;
    const Eigen::Vector2d rel = cr.tin - cr.arc.a;
    cr.arc.angle0 = std::atan2(rel.y(), rel.x());
    cr.arc.sweep = sgn * phi;
    cr.arc.length = r * phi;
    cr.has_arc = true;
  }
  double s = 0;
  const bool stop_at_corners = rc.pause_s > 0 || rc.fillet_m <= 0;
  auto add = [&](RouteSegment sg) {
    sg.s0 = s;
    s += sg.length;
    return segs.push_back(sg) == rt::Status::kOk;
  };
  const std::size_t legs = closed ? n : n - 1;
  for (std::size_t k = 0; k < legs; ++k) {
    const Corner& from = corners[k];
    const Corner& to = corners[(k + 1) % n];
    RouteSegment line;
    line.a = from.tout;
    line.b = to.tin;
    line.length = (line.b - line.a).norm();
    if (line.length > 1e-6 && !add(line)) return WorldStatus::kTooManySegments;
    const bool last_open = !closed && k + 1 == legs;
    if (stop_at_corners && !last_open) (void)stops.push_back(s);
    if (to.has_arc && (closed || k + 1 < n - 1)) {
      if (!add(to.arc)) return WorldStatus::kTooManySegments;
    }
  }
  return segs.empty() ? WorldStatus::kBadConfig : WorldStatus::kOk;
}

double World::route_length(std::size_t i) const {
  const auto& segs = routes_[i];
  return segs.empty() ? 0.0 : segs.back().s0 + segs.back().length;
}

void World::route_point(std::size_t i, double s, Eigen::Vector2d& p, Eigen::Vector2d& tangent) const {
  const auto& segs = routes_[i];
  const RouteConfig& rc = cfg_.targets[i].route;
  if (segs.empty()) {
    p = Eigen::Vector2d(rc.center_n_m, rc.center_e_m);
    tangent = Eigen::Vector2d(std::cos(rc.heading_rad), std::sin(rc.heading_rad));
    return;
  }
  const double len = route_length(i);
  if (closed_[i]) {
    s = std::fmod(s, len);
    if (s < 0) s += len;
  } else {
    s = std::clamp(s, 0.0, len);
  }
  std::size_t k = 0;
  while (k + 1 < segs.size() && s > segs[k].s0 + segs[k].length) ++k;
  const RouteSegment& sg = segs[k];
  const double f = std::clamp(s - sg.s0, 0.0, sg.length);
  if (!sg.arc) {
    tangent = (sg.b - sg.a) / sg.length;
    p = sg.a + f * tangent;
  } else {
    const double ang = sg.angle0 + sg.sweep * (f / sg.length);
    p = sg.a + sg.radius * Eigen::Vector2d(std::cos(ang), std::sin(ang));
    const double sgn = sg.sweep > 0 ? 1.0 : -1.0;
    tangent = sgn * Eigen::Vector2d(-std::sin(ang), std::cos(ang));
  }
}

void World::step(double t_s, double dt_s) {
  for (std::size_t i = 0; i < cfg_.targets.size(); ++i) {
    const RouteConfig& rc = cfg_.targets[i].route;
    TargetState& ts = targets_[i];
    const Eigen::Vector2d v_prev = ts.vel_ne;
    if (routes_[i].empty()) {
      ts.vel_ne.setZero();
      ts.acc_ne.setZero();
      ts.moving = false;
      continue;
    }
    const double len = route_length(i);
    const auto& stops = stops_[i];
    double v_des = (t_s >= rc.start_s) ? rc.speed_m_s : 0.0;
    if (ts.pause_left_s > 0) {
      ts.pause_left_s -= dt_s;
      v_des = 0;
      ts.speed_m_s = 0;
    } else {
      // Distance to the next stop point (pauses and sharp corners) or the end of an open route.
      double d_stop = 1e18;
      bool pause_point = false;
      const std::size_t nstops = stops.size();
      if (nstops > 0 && (closed_[i] || ts.next_stop < nstops)) {
        const double lap = closed_[i] ? static_cast<double>(ts.next_stop / nstops) : 0.0;
        const double stop_abs = lap * len + stops[ts.next_stop % nstops];
        d_stop = stop_abs - ts.s_m;
        pause_point = true;
      }
      if (!closed_[i] && len - ts.s_m < d_stop) {
        d_stop = len - ts.s_m;
        pause_point = false;
      }
      v_des = std::min(v_des, std::sqrt(2.0 * rc.accel_m_s2 * std::max(0.0, d_stop)) + 0.05);
      const double dv = std::clamp(v_des - ts.speed_m_s, -rc.accel_m_s2 * dt_s, rc.accel_m_s2 * dt_s);
      ts.speed_m_s = std::max(0.0, ts.speed_m_s + dv);
      double ds = ts.speed_m_s * dt_s;
      if (ds >= d_stop) {  // arrive at the stop point
        ds = std::max(0.0, d_stop);
        if (pause_point) {
          ts.pause_left_s = rc.pause_s;
          ++ts.next_stop;
        }
        ts.speed_m_s = 0;
      }
      ts.s_m += ds;
      if (!closed_[i]) ts.s_m = std::min(ts.s_m, len);
    }
    Eigen::Vector2d p, tan;
    route_point(i, ts.s_m, p, tan);
    ts.pos_ne = p;
    // The body turns with the path, at most 1 rad per kTurnRadiusM of travel: a car standing at a
    // sharp corner keeps facing the way it came and turns onto the next leg as it drives off
    // (it used to face the next leg the instant it stopped: its box turned 90 deg in one frame).
    // Fillets of kTurnRadiusM and more are followed exactly.
    constexpr double kTurnRadiusM = 1.0;
    const double want = std::atan2(tan.y(), tan.x());
    const double turn = std::remainder(want - ts.heading_rad, 2.0 * 3.14159265358979323846);
    const double max_turn = ts.speed_m_s * dt_s / kTurnRadiusM;
    if (std::abs(turn) <= max_turn) ts.heading_rad = want;
    else if (ts.speed_m_s > 0) ts.heading_rad = std::remainder(ts.heading_rad + std::copysign(max_turn, turn), 2.0 * 3.14159265358979323846);
    ts.vel_ne = ts.speed_m_s * tan;
    ts.acc_ne = dt_s > 0 ? Eigen::Vector2d((ts.vel_ne - v_prev) / dt_s) : Eigen::Vector2d::Zero();
    ts.moving = ts.speed_m_s > 1e-3;
  }
}

GroundBox World::target_box(std::size_t i) const {
  const TargetConfig& tc = cfg_.targets[i];
  GroundBox b;
  b.center_ne = targets_[i].pos_ne;
  b.yaw_rad = targets_[i].heading_rad;
  b.length_m = tc.length_m;
  b.width_m = tc.width_m;
  b.height_m = tc.height_m;
  return b;
}

GroundBox World::structure_box(std::size_t i) const {
  const StructureConfig& s = cfg_.structures[i];
  GroundBox b;
  b.center_ne = Eigen::Vector2d(s.north_m, s.east_m);
  b.yaw_rad = s.yaw_rad;
  b.length_m = s.length_m;
  b.width_m = s.width_m;
  if (s.kind == StructureKind::kTree) {  // the box is the trunk
    b.length_m = std::min(s.length_m, 0.6);
    b.width_m = std::min(s.width_m, 0.6);
  }
  b.height_m = s.height_m;
  return b;
}

bool World::canopy(std::size_t i, Eigen::Vector3d& c, double& r) const {
  const StructureConfig& s = cfg_.structures[i];
  if (s.kind != StructureKind::kTree) return false;
  r = s.canopy_radius_m;
  c = Eigen::Vector3d(s.north_m, s.east_m, -(s.height_m + 0.8 * r));
  return true;
}

namespace {
double sphere_hit(const Eigen::Vector3d& p, const Eigen::Vector3d& d, const Eigen::Vector3d& c, double r,
                  double t_max) {
  const Eigen::Vector3d oc = p - c;
  const double b = oc.dot(d);
  const double cc = oc.squaredNorm() - r * r;
  const double disc = b * b - cc;
  if (disc < 0) return -1;
  const double sq = std::sqrt(disc);
  double t = -b - sq;
  if (t < 0) t = -b + sq;
  return (t >= 0 && t <= t_max) ? t : -1;
}
}  // namespace

double World::raycast(const Eigen::Vector3d& p, const Eigen::Vector3d& d, double t_max, bool with_targets) const {
  double best = -1;
  auto take = [&](double t) {
    if (t >= 0 && t <= t_max && (best < 0 || t < best)) best = t;
  };
  if (d.z() > 1e-9 && p.z() < 0) take(-p.z() / d.z());
  for (std::size_t i = 0; i < cfg_.structures.size(); ++i) {
    take(structure_box(i).ray_hit(p, d, t_max));
    Eigen::Vector3d c;
    double r;
    if (canopy(i, c, r)) take(sphere_hit(p, d, c, r, t_max));
  }
  if (with_targets) {
    for (std::size_t i = 0; i < cfg_.targets.size(); ++i) take(target_box(i).ray_hit(p, d, t_max));
  }
  return best;
}

double World::visible_fraction(std::size_t target, const Eigen::Vector3d& eye) const {
  const GroundBox b = target_box(target);
  std::array<Eigen::Vector3d, 8> c;
  GroundBox inset = b;
  inset.length_m *= 0.8;
  inset.width_m *= 0.8;
  inset.height_m *= 0.95;
  inset.corners(c);
  const Eigen::Vector3d pts[5] = {Eigen::Vector3d(b.center_ne.x(), b.center_ne.y(), -0.5 * b.height_m), c[4], c[5],
                                  c[6], c[7]};
  int visible = 0;
  for (const auto& q : pts) {
    const Eigen::Vector3d dv = q - eye;
    const double dist = dv.norm();
    if (dist < 1e-6) continue;
    const Eigen::Vector3d d = dv / dist;
    bool blocked = false;
    for (std::size_t i = 0; i < cfg_.structures.size() && !blocked; ++i) {
      const double t = structure_box(i).ray_hit(eye, d, dist - 0.05);
      if (t >= 0) blocked = true;
      Eigen::Vector3d cc;
      double r;
      if (!blocked && canopy(i, cc, r) && sphere_hit(eye, d, cc, r, dist - 0.05) >= 0) blocked = true;
    }
    if (!blocked) ++visible;
  }
  return visible / 5.0;
}

}  // namespace kestrel::hal::sim
