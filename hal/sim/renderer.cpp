#include "hal/sim/renderer.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <opencv2/imgproc.hpp>

namespace kestrel::hal::sim {
namespace {
constexpr int kNoiseSlack = 8192;
constexpr double kNear = 0.25;  // near clipping plane, m
const Eigen::Vector3d kSunFrom = Eigen::Vector3d(-0.35, 0.45, -0.82).normalized();  // towards the sun, NED

std::uint8_t shade(std::uint8_t albedo, const Eigen::Vector3d& n) {
  const double l = 0.55 + 0.45 * std::max(0.0, n.dot(kSunFrom));
  return static_cast<std::uint8_t>(std::clamp(albedo * l, 0.0, 255.0));
}
std::array<std::uint8_t, 3> shade3(const std::array<std::uint8_t, 3>& c, const Eigen::Vector3d& n) {
  return {shade(c[0], n), shade(c[1], n), shade(c[2], n)};
}
std::uint8_t scale(std::uint8_t g, double f) { return static_cast<std::uint8_t>(std::clamp(g * f, 0.0, 255.0)); }
std::array<std::uint8_t, 3> scale3(const std::array<std::uint8_t, 3>& c, double f) {
  return {scale(c[0], f), scale(c[1], f), scale(c[2], f)};
}

// Scanline fill, 8UC1 or 8UC3; pixel x covers [x - 0.5, x + 0.5) (centres at integer
// coordinates). span(y, xl, xr): the shape's extent on the horizontal line at y, false if it
// misses it. OpenCV's fillConvexPoly allocates per call (and has no coverage); this does not.
// Hard (aa false): a pixel is set when its centre is inside. A hard-edged object moves in
// whole-pixel steps: a car 0.5 px/frame shows 0 or 1 px of motion on alternate frames, and a
// stopped car's edges jump against the (bilinear) ground while the camera moves.
// Anti-aliased (aa true): each pixel row is sampled on kSub sub-scanlines; a pixel's coverage
// is the mean over them of its overlap with the span, and the colour is blended by it.
constexpr int kSub = 4;

void set_run(std::uint8_t* row, int ch, int x0, int x1, const std::uint8_t* colour) {
  if (ch == 1) {
    std::memset(row + x0, colour[0], static_cast<std::size_t>(x1 - x0 + 1));
    return;
  }
  for (int x = x0; x <= x1; ++x) {
    row[3 * x] = colour[0];
    row[3 * x + 1] = colour[1];
    row[3 * x + 2] = colour[2];
  }
}

template <class Span>
void fill_rows(cv::Mat& img, double ymin, double ymax, const Span& span, const std::uint8_t* colour, bool aa) {
  const int ch = img.channels();
  if (!aa) {
    const int y0 = std::max(0, static_cast<int>(std::ceil(ymin)));
    const int y1 = std::min(img.rows - 1, static_cast<int>(std::floor(ymax)));
    for (int y = y0; y <= y1; ++y) {
      double xl = 0, xr = 0;
      if (!span(static_cast<double>(y), xl, xr)) continue;
      const int x0 = std::max(0, static_cast<int>(std::ceil(xl)));
      const int x1 = std::min(img.cols - 1, static_cast<int>(std::floor(xr)));
      if (x1 >= x0) set_run(img.ptr<std::uint8_t>(y), ch, x0, x1, colour);
    }
    return;
  }
  const int y0 = std::max(0, static_cast<int>(std::floor(ymin + 0.5)));
  const int y1 = std::min(img.rows - 1, static_cast<int>(std::floor(ymax + 0.5)));
  for (int y = y0; y <= y1; ++y) {
    std::array<double, kSub> xl{}, xr{};
    std::array<bool, kSub> hit{};
    double lo = 1e18, hi = -1e18, in_lo = -1e18, in_hi = 1e18;
    bool any = false, all = true;
    for (std::size_t k = 0; k < kSub; ++k) {
      const double ys = y - 0.5 + (static_cast<double>(k) + 0.5) / kSub;
      hit[k] = span(ys, xl[k], xr[k]) && xr[k] > xl[k];
      if (!hit[k]) {
        all = false;
        continue;
      }
      any = true;
      lo = std::min(lo, xl[k]);
      hi = std::max(hi, xr[k]);
      in_lo = std::max(in_lo, xl[k]);
      in_hi = std::min(in_hi, xr[k]);
    }
    if (!any) continue;
    const int x0 = std::max(0, static_cast<int>(std::floor(lo + 0.5)));
    const int x1 = std::min(img.cols - 1, static_cast<int>(std::floor(hi + 0.5)));
    // Fully covered pixels: [x - 0.5, x + 0.5] inside every sub-scanline's span.
    int f0 = x1 + 1, f1 = x1;
    if (all) {
      f0 = std::max(x0, static_cast<int>(std::ceil(in_lo + 0.5)));
      f1 = std::min(x1, static_cast<int>(std::floor(in_hi - 0.5)));
      if (f1 < f0) f0 = x1 + 1, f1 = x1;
    }
    std::uint8_t* row = img.ptr<std::uint8_t>(y);
    for (int x = x0; x <= x1; ++x) {
      if (x == f0) {
        set_run(row, ch, f0, f1, colour);
        x = f1;
        continue;
      }
      double cov = 0;
      for (std::size_t k = 0; k < kSub; ++k)
        if (hit[k]) cov += std::max(0.0, std::min(x + 0.5, xr[k]) - std::max(x - 0.5, xl[k]));
      const int a = static_cast<int>(std::lround(256.0 * cov / kSub));
      if (a <= 0) continue;
      for (int c = 0; c < ch; ++c) {
        std::uint8_t& d = row[ch * x + c];
        d = static_cast<std::uint8_t>((d * (256 - a) + colour[c] * a + 128) >> 8);
      }
    }
  }
}

void fill_convex(cv::Mat& img, const Eigen::Vector2d* p, int n, const std::uint8_t* colour, bool aa) {
  double ymin = 1e18, ymax = -1e18;
  for (int i = 0; i < n; ++i) {
    ymin = std::min(ymin, p[i].y());
    ymax = std::max(ymax, p[i].y());
  }
  auto span = [&](double ys, double& xl, double& xr) {
    xl = 1e18;
    xr = -1e18;
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector2d& a = p[i];
      const Eigen::Vector2d& b = p[(i + 1) % n];
      if ((a.y() <= ys && b.y() >= ys) || (b.y() <= ys && a.y() >= ys)) {
        if (std::abs(b.y() - a.y()) < 1e-12) {
          xl = std::min(xl, std::min(a.x(), b.x()));
          xr = std::max(xr, std::max(a.x(), b.x()));
          continue;
        }
        const double x = a.x() + (ys - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
        xl = std::min(xl, x);
        xr = std::max(xr, x);
      }
    }
    return xr >= xl;
  };
  fill_rows(img, ymin, ymax, span, colour, aa);
}

void fill_disc(cv::Mat& img, const Eigen::Vector2d& c, double r, const std::uint8_t* colour, bool aa) {
  auto span = [&](double ys, double& xl, double& xr) {
    const double dy = ys - c.y();
    if (std::abs(dy) > r) return false;
    const double hw = std::sqrt(r * r - dy * dy);
    xl = c.x() - hw;
    xr = c.x() + hw;
    return true;
  };
  fill_rows(img, c.y() - r, c.y() + r, span, colour, aa);
}
}  // namespace

Eigen::Matrix3d CameraMount::R_bc() const {
  const double s = std::sin(pitch_down_rad), c = std::cos(pitch_down_rad);
  Eigen::Matrix3d base;
  base.col(0) = Eigen::Vector3d(0, 1, 0);
  base.col(1) = Eigen::Vector3d(-s, 0, c);
  base.col(2) = Eigen::Vector3d(c, 0, s);
  const Eigen::Matrix3d yaw = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3d roll = Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return yaw * base * roll;
}

algo::CameraStatus Renderer::init(const algo::CameraModel& cam, const CameraMount& mount, double noise_sigma,
                                  std::uint64_t seed) {
  if (!cam.valid()) return algo::CameraStatus::kInvalid;
  cam_ = cam;
  mount_ = mount;
  R_bc_ = mount.R_bc();
  rng_.reseed(seed, 202);
  const int w = cam.intrinsics().width, h = cam.intrinsics().height;
  rays_.create(h, w, CV_32FC2);
  grey_.create(h, w, CV_8UC1);
  out_.create(h, w, CV_8UC1);
  tmp_.create(h, w, CV_8UC1);
  bgr_.create(h, w, CV_8UC3);
  bgr_.setTo(cv::Scalar(0, 0, 0));
  r_max_ = 0;
  for (int y = 0; y < h; ++y) {
    cv::Vec2f* r = rays_.ptr<cv::Vec2f>(y);
    for (int x = 0; x < w; ++x) {
      Eigen::Vector2d n;
      if (cam.unproject(Eigen::Vector2d(x, y), n) != algo::CameraStatus::kOk) {
        n = Eigen::Vector2d((x - cam.intrinsics().cx) / cam.intrinsics().fx, (y - cam.intrinsics().cy) / cam.intrinsics().fy);
      }
      r[x] = cv::Vec2f(static_cast<float>(n.x()), static_cast<float>(n.y()));
      r_max_ = std::max(r_max_, n.norm());
    }
  }
  r_max_ *= 1.3;
  noise_.create(1, w * h + kNoiseSlack, CV_16S);
  std::int16_t* nz = noise_.ptr<std::int16_t>(0);
  for (int i = 0; i < noise_.cols; ++i) {
    nz[i] = static_cast<std::int16_t>(std::lround(std::clamp(rng_.normal(noise_sigma), -120.0, 120.0)));
  }
  return algo::CameraStatus::kOk;
}

void Renderer::camera_pose(const Eigen::Vector3d& p_n, const Eigen::Quaterniond& q_nb, Eigen::Matrix3d& R_nc,
                           Eigen::Vector3d& c_n) const {
  const Eigen::Matrix3d R_nb = q_nb.normalized().toRotationMatrix();
  R_nc = R_nb * R_bc_;
  c_n = p_n + R_nb * mount_.offset_b;
}

bool Renderer::project(const Eigen::Vector3d& X_n, const Eigen::Vector3d& p_n, const Eigen::Quaterniond& q_nb,
                       Eigen::Vector2d& eps, Eigen::Vector2d& px) const {
  Eigen::Matrix3d R_nc;
  Eigen::Vector3d c_n;
  camera_pose(p_n, q_nb, R_nc, c_n);
  const Eigen::Vector3d pc = R_nc.transpose() * (X_n - c_n);
  if (pc.z() <= 0.05) return false;
  eps = pc.head<2>() / pc.z();
  px = cam_.project(eps);
  return true;
}

Eigen::Vector2d Renderer::to_pixel(const Eigen::Vector3d& pc) const {
  const Eigen::Vector2d n = pc.head<2>() / pc.z();
  Eigen::Vector2d px;
  if (cam_.has_distortion() && n.norm() < r_max_) {
    px = cam_.project(n);
  } else {
    const auto& k = cam_.intrinsics();
    px = Eigen::Vector2d(k.fx * n.x() + k.cx, k.fy * n.y() + k.cy);
  }
  constexpr double kLim = 1e5;
  return {std::clamp(px.x(), -kLim, kLim), std::clamp(px.y(), -kLim, kLim)};
}

void Renderer::draw_face(const Eigen::Vector3d* quad, std::uint8_t grey, const std::array<std::uint8_t, 3>& bgr,
                         bool colour) {
  // Camera-frame vertices, clipped against z = kNear (Sutherland-Hodgman, one plane).
  std::array<Eigen::Vector3d, 4> in;
  for (int i = 0; i < 4; ++i) in[static_cast<std::size_t>(i)] = R_cn_ * (quad[i] - c_n_);
  std::array<Eigen::Vector3d, kMaxPolyVerts> out;
  int n = 0;
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector3d& a = in[static_cast<std::size_t>(i)];
    const Eigen::Vector3d& b = in[static_cast<std::size_t>((i + 1) % 4)];
    const bool ain = a.z() >= kNear, bin = b.z() >= kNear;
    if (ain) out[static_cast<std::size_t>(n++)] = a;
    if (ain != bin) {
      const double t = (kNear - a.z()) / (b.z() - a.z());
      out[static_cast<std::size_t>(n++)] = a + t * (b - a);
    }
  }
  if (n < 3) return;
  // Subdivide long edges a little when the lens distorts, so straight 3D edges bend like the lens.
  std::array<Eigen::Vector2d, kMaxPolyVerts> pts;
  for (int i = 0; i < n; ++i) pts[static_cast<std::size_t>(i)] = to_pixel(out[static_cast<std::size_t>(i)]);
  fill_convex(grey_, pts.data(), n, &grey, aa_);
  if (colour) fill_convex(bgr_, pts.data(), n, bgr.data(), aa_);
}

void Renderer::draw_disc(const Eigen::Vector3d& c_world, double r, std::uint8_t grey,
                         const std::array<std::uint8_t, 3>& bgr, bool colour) {
  const Eigen::Vector3d pc = R_cn_ * (c_world - c_n_);
  if (pc.z() < kNear + r) return;
  const Eigen::Vector2d c = to_pixel(pc);
  const double rad_px = std::min(1e5, cam_.intrinsics().fx * r / pc.z());
  if (rad_px < 0.5) return;
  fill_disc(grey_, c, rad_px, &grey, aa_);
  if (colour) fill_disc(bgr_, c, rad_px, bgr.data(), aa_);
}

// pattern: 0 plain, 1 building windows, 2 vehicle (windows band, roof marking), 3 person.
void Renderer::draw_box(const GroundBox& b, std::uint8_t grey, const std::array<std::uint8_t, 3>& bgr, int pattern,
                        bool colour) {
  std::array<Eigen::Vector3d, 8> c;
  b.corners(c);
  // Faces: 4 sides (i, i+1, i+5, i+4) and the top (4..7). The bottom is never visible.
  for (int f = 0; f < 5; ++f) {
    Eigen::Vector3d q[4];
    if (f < 4) {
      const auto i = static_cast<std::size_t>(f), j = static_cast<std::size_t>((f + 1) % 4);
      q[0] = c[i];
      q[1] = c[j];
      q[2] = c[j + 4];
      q[3] = c[i + 4];
    } else {
      q[0] = c[4];
      q[1] = c[5];
      q[2] = c[6];
      q[3] = c[7];
    }
    const Eigen::Vector3d centre = 0.25 * (q[0] + q[1] + q[2] + q[3]);
    Eigen::Vector3d nrm;
    if (f < 4) {
      const Eigen::Vector3d mid = Eigen::Vector3d(b.center_ne.x(), b.center_ne.y(), centre.z());
      nrm = (centre - mid).normalized();
    } else {
      nrm = Eigen::Vector3d(0, 0, -1);
    }
    if (nrm.dot(c_n_ - centre) <= 0) continue;  // back face
    const std::uint8_t g = shade(grey, nrm);
    const auto col = shade3(bgr, nrm);
    draw_face(q, g, col, colour);
    // Surface detail: inset quads (windows, roof marks, clothing) give the tracker corners.
    auto inset = [&](double u0, double u1, double v0, double v1, double f_shade) {
      // Bilinear patch in face coordinates: u along q0->q1, v along q0->q3.
      Eigen::Vector3d p[4];
      const double us[4] = {u0, u1, u1, u0}, vs[4] = {v0, v0, v1, v1};
      for (int k = 0; k < 4; ++k) {
        p[k] = q[0] + us[k] * (q[1] - q[0]) + vs[k] * (q[3] - q[0]);
      }
      draw_face(p, scale(g, f_shade), scale3(col, f_shade), colour);
    };
    if (pattern == 1 && f < 4) {
      const double wlen = (q[1] - q[0]).norm(), hgt = (q[3] - q[0]).norm();
      const int cols = std::clamp(static_cast<int>(wlen / 2.5), 1, 6);
      const int rows = std::clamp(static_cast<int>(hgt / 3.0), 1, 6);
      for (int r = 0; r < rows; ++r) {
        for (int k = 0; k < cols; ++k) {
          inset((k + 0.25) / cols, (k + 0.75) / cols, (r + 0.35) / rows, (r + 0.75) / rows, 0.45);
        }
      }
    } else if (pattern == 1 && f == 4) {
      inset(0.15, 0.45, 0.2, 0.5, 0.8);
    } else if (pattern == 2 && f < 4) {
      // Side: window band, two wheels, a door line (corners for the feature tracker).
      inset(0.12, 0.45, 0.55, 0.88, 0.25);
      inset(0.55, 0.88, 0.55, 0.88, 0.25);
      inset(0.1, 0.25, 0.0, 0.3, 0.15);
      inset(0.75, 0.9, 0.0, 0.3, 0.15);
      inset(0.48, 0.52, 0.2, 0.5, 0.5);
    } else if (pattern == 2 && f == 4) {
      inset(0.05, 0.25, 0.1, 0.9, 0.3);    // windscreen
      inset(0.8, 0.95, 0.15, 0.85, 0.35);  // rear window
      inset(0.35, 0.7, 0.15, 0.35, 0.55);  // roof stripes
      inset(0.35, 0.7, 0.65, 0.85, 0.55);
      inset(0.45, 0.6, 0.4, 0.6, 0.3);
    } else if (pattern == 3 && f < 4) {
      inset(0.0, 1.0, 0.0, 0.45, 0.5);  // trousers
    } else if (pattern == 3 && f == 4) {
      inset(0.25, 0.75, 0.25, 0.75, 1.5);  // head
    }
  }
}

void Renderer::render(const World& world, const Eigen::Vector3d& p_n, const Eigen::Quaterniond& q_nb,
                      const RenderOptions& opt) {
  aa_ = opt.antialias;
  Eigen::Matrix3d R_nc;
  camera_pose(p_n, q_nb, R_nc, c_n_);
  R_cn_ = R_nc.transpose();
  const int w = grey_.cols, h = grey_.rows;

  // 1. Ground: ray table -> ground plane (D = 0) -> texture coordinates -> bilinear sample
  //    (own loop: cv::remap allocates per call and needs a map buffer).
  const float r00 = static_cast<float>(R_nc(0, 0)), r01 = static_cast<float>(R_nc(0, 1)), r02 = static_cast<float>(R_nc(0, 2));
  const float r10 = static_cast<float>(R_nc(1, 0)), r11 = static_cast<float>(R_nc(1, 1)), r12 = static_cast<float>(R_nc(1, 2));
  const float r20 = static_cast<float>(R_nc(2, 0)), r21 = static_cast<float>(R_nc(2, 1)), r22 = static_cast<float>(R_nc(2, 2));
  const float inv_texel = static_cast<float>(1.0 / world.texel_m());
  const float org = static_cast<float>(world.ground_origin_m());
  const float cn = static_cast<float>(c_n_.x()), ce = static_cast<float>(c_n_.y());
  const float height = static_cast<float>(-c_n_.z());  // camera height above ground
  constexpr float kMaxRange = 600.0f;
  const cv::Mat& tex = world.ground_texture();
  const int tw = tex.cols, th = tex.rows;
  const auto tstep = static_cast<std::ptrdiff_t>(tex.step[0]);
  const std::uint8_t* tdata = tex.data;
  const std::uint8_t sky = world.config().sky_grey;
  for (int y = 0; y < h; ++y) {
    const cv::Vec2f* r = rays_.ptr<cv::Vec2f>(y);
    std::uint8_t* dst = grey_.ptr<std::uint8_t>(y);
    for (int x = 0; x < w; ++x) {
      const float rx = r[x][0], ry = r[x][1];
      const float dz = r20 * rx + r21 * ry + r22;
      const float t = height / dz;
      if (!(dz > 1e-4f) || !(height > 0) || t > kMaxRange) {
        dst[x] = sky;
        continue;
      }
      const float u = (ce + t * (r10 * rx + r11 * ry + r12) - org) * inv_texel;
      const float v = (cn + t * (r00 * rx + r01 * ry + r02) - org) * inv_texel;
      if (!(u >= 0.0f && v >= 0.0f && u < static_cast<float>(tw - 1) && v < static_cast<float>(th - 1))) {
        dst[x] = sky;
        continue;
      }
      const int iu = static_cast<int>(u), iv = static_cast<int>(v);
      const int fu = static_cast<int>((u - static_cast<float>(iu)) * 256.0f);
      const int fv = static_cast<int>((v - static_cast<float>(iv)) * 256.0f);
      const std::uint8_t* p = tdata + iv * tstep + iu;
      const int top = p[0] * (256 - fu) + p[1] * fu;
      const int bot = p[tstep] * (256 - fu) + p[tstep + 1] * fu;
      dst[x] = static_cast<std::uint8_t>((top * (256 - fv) + bot * fv + 32768) >> 16);
    }
  }
  if (opt.colour) cv::cvtColor(grey_, bgr_, cv::COLOR_GRAY2BGR);

  // 2. Objects, far to near (painter's algorithm over whole convex objects).
  const auto& wc = world.config();
  const std::size_t ns = wc.structures.size(), nt = world.target_count();
  std::size_t n = 0;
  for (std::size_t i = 0; i < ns + nt; ++i) {
    Eigen::Vector3d centre;
    if (i < ns) {
      const auto& s = wc.structures[i];
      centre = Eigen::Vector3d(s.north_m, s.east_m, -0.5 * s.height_m);
    } else {
      const auto& t = world.target(i - ns);
      centre = Eigen::Vector3d(t.pos_ne.x(), t.pos_ne.y(), -0.5 * wc.targets[i - ns].height_m);
    }
    const Eigen::Vector3d pc = R_cn_ * (centre - c_n_);
    if (pc.z() < -30.0) continue;  // well behind the camera
    order_[n] = DepthKey{static_cast<float>((centre - c_n_).norm()), static_cast<std::uint16_t>(i)};
    ++n;
  }
  std::sort(order_.begin(), order_.begin() + static_cast<std::ptrdiff_t>(n),
            [](const DepthKey& a, const DepthKey& b) { return a.d > b.d || (a.d == b.d && a.i < b.i); });
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = order_[k].i;
    if (i < ns) {
      const auto& s = wc.structures[i];
      if (s.kind == StructureKind::kTree) {
        GroundBox trunk = world.structure_box(i);
        draw_box(trunk, scale(s.grey, 0.6), scale3(s.bgr, 0.6), 0, opt.colour);
        Eigen::Vector3d cc;
        double rad;
        (void)world.canopy(i, cc, rad);
        draw_disc(cc, rad, s.grey, s.bgr, opt.colour);
        // Leaf clumps on the camera-facing side (fixed per tree: derived from its index).
        const Eigen::Vector3d to_eye = (c_n_ - cc).normalized();
        for (int b = 0; b < 7; ++b) {
          const double a = 2.399963 * (b + 1.0 + static_cast<double>(i));
          const double zc = -1.0 + 2.0 * (b + 0.5) / 7.0;
          const double rr = std::sqrt(std::max(0.0, 1 - zc * zc));
          Eigen::Vector3d dir(rr * std::cos(a), rr * std::sin(a), zc);
          if (dir.dot(to_eye) < 0.1) continue;
          const double f = (b % 2 == 0) ? 0.7 : 1.3;
          draw_disc(cc + 0.75 * rad * dir, 0.3 * rad, scale(s.grey, f), scale3(s.bgr, f), opt.colour);
        }
      } else {
        draw_box(world.structure_box(i), s.grey, s.bgr, s.kind == StructureKind::kBox ? 1 : 0, opt.colour);
      }
    } else {
      if (static_cast<int>(i - ns) == opt.hidden_target) continue;
      const auto& tc = wc.targets[i - ns];
      draw_box(world.target_box(i - ns), tc.grey, tc.bgr, tc.kind == TargetKind::kVehicle ? 2 : 3, opt.colour);
    }
  }

  // 3. Exposure LUT + sensor noise (bank at a random offset), then optional motion blur.
  for (int v = 0; v < 256; ++v) {
    lut_[static_cast<std::size_t>(v)] =
        static_cast<std::uint8_t>(std::clamp(std::lround(opt.gain * v + opt.bias), 0L, 255L));
  }
  const std::int16_t* nz = noise_.ptr<std::int16_t>(0) + rng_.below(kNoiseSlack);
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* src = grey_.ptr<std::uint8_t>(y);
    std::uint8_t* dst = out_.ptr<std::uint8_t>(y);
    const std::int16_t* nrow = nz + static_cast<std::ptrdiff_t>(y) * w;
    for (int x = 0; x < w; ++x) {
      const int v = lut_[src[x]] + nrow[x];
      dst[x] = static_cast<std::uint8_t>(v < 0 ? 0 : (v > 255 ? 255 : v));
    }
  }
  if (opt.blur_px > 1) {
    out_.copyTo(tmp_);
    cv::blur(tmp_, out_, opt.blur_vertical ? cv::Size(1, opt.blur_px) : cv::Size(opt.blur_px, 1));
  }
}

}  // namespace kestrel::hal::sim
