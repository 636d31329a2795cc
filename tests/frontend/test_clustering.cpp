// Moving-feature clustering (algo/frontend/clustering): single linkage inside the radius, and
// the flow-aware far link that joins the two ends of one slow rigid target (same compensated
// flow) but not two targets that move differently.
#include <cmath>
#include <vector>

#include <catch2/catch.hpp>

#include "algo/frontend/clustering.h"
#include "tests/support/alloc_guard.h"

using namespace kestrel::algo;

namespace {

// n features in a 0.01-wide patch around c, all with flow f (normalized per frame).
void patch(std::vector<ClusterInput>& v, Eigen::Vector2f c, Eigen::Vector2f f, int n) {
  for (int i = 0; i < n; ++i) {
    const float a = 0.7f * static_cast<float>(i);
    v.push_back({c + 0.005f * Eigen::Vector2f(std::cos(a), std::sin(a)) * static_cast<float>(i % 3) / 2.0f, f});
  }
}

ClusterParams params(float far, float tol) {
  ClusterParams p;
  p.radius = 0.06f;  // ~30 px at f = 500
  p.min_size = 3;
  p.max_extent = 0.5f;
  p.far_radius = far;
  p.flow_tol = tol;
  return p;
}

}  // namespace

TEST_CASE("Clustering: two ends of one slow target join only with the flow-aware link", "[frontend][cluster]") {
  // A car's rear and front ends 0.14 apart (~70 px), its middle untextured (no moving features),
  // both ends with the car's compensated flow (0.4 px/frame at f = 500).
  const Eigen::Vector2f flow(0.0f, -0.0008f);
  std::vector<ClusterInput> pts;
  patch(pts, {0.0f, 0.04f}, flow, 6);
  patch(pts, {0.0f, -0.10f}, flow, 5);
  FeatureClusterer c;
  MeasurementScan scan;
  SECTION("radius only: two measurements, one per end") {
    c.run(pts.data(), pts.size(), 1.0f / 30, params(0.0f, 0.0f), scan);
    REQUIRE(scan.z.size() == 2);
  }
  SECTION("far link 0.16 with the flows agreeing: one measurement at the middle of all features") {
    c.run(pts.data(), pts.size(), 1.0f / 30, params(0.16f, 0.0014f), scan);
    REQUIRE(scan.z.size() == 1);
    Eigen::Vector2f mean = Eigen::Vector2f::Zero();
    for (const auto& p : pts) mean += p.pos;
    mean /= static_cast<float>(pts.size());
    CHECK((scan.z[0].pos - mean).norm() < 1e-5f);
    CHECK(scan.z[0].support == pts.size());
    CHECK(scan.z[0].box.y1 - scan.z[0].box.y0 > 0.13f);
    for (std::size_t i = 0; i < pts.size(); ++i) CHECK(c.label(i) == 0);
  }
  SECTION("far link shorter than the gap: still two") {
    c.run(pts.data(), pts.size(), 1.0f / 30, params(0.1f, 0.0014f), scan);
    REQUIRE(scan.z.size() == 2);
  }
}

TEST_CASE("Clustering: a crossing target with another flow stays a separate measurement", "[frontend][cluster]") {
  // Followed car moving down the image at 2.2 px/frame, a distractor 0.1 away crossing it
  // sideways at the same speed: flows differ by ~3 px/frame, far above the tolerance.
  std::vector<ClusterInput> pts;
  patch(pts, {0.0f, 0.0f}, {0.0f, 0.0044f}, 8);
  patch(pts, {0.1f, 0.0f}, {-0.0044f, 0.0f}, 8);
  FeatureClusterer c;
  MeasurementScan scan;
  c.run(pts.data(), pts.size(), 1.0f / 30, params(0.16f, 0.0014f), scan);
  REQUIRE(scan.z.size() == 2);
  // Each measurement carries its own group's velocity (flow / dt).
  for (const auto& z : scan.z) {
    const bool followed = std::abs(z.pos.x()) < 0.02f;
    CHECK(z.vel.x() == Approx(followed ? 0.0f : -0.0044f * 30).margin(1e-4));
    CHECK(z.vel.y() == Approx(followed ? 0.0044f * 30 : 0.0f).margin(1e-4));
  }
  SECTION("within the plain radius they link whatever their flows") {
    std::vector<ClusterInput> near;
    patch(near, {0.0f, 0.0f}, {0.0f, 0.0044f}, 8);
    patch(near, {0.03f, 0.0f}, {-0.0044f, 0.0f}, 8);
    c.run(near.data(), near.size(), 1.0f / 30, params(0.16f, 0.0014f), scan);
    CHECK(scan.z.size() == 1);
  }
}

TEST_CASE("Clustering: the far link allocates nothing and ignores a zero tolerance", "[frontend][cluster][alloc]") {
  std::vector<ClusterInput> pts;
  patch(pts, {0.0f, 0.04f}, {0.0f, -0.0008f}, 6);
  patch(pts, {0.0f, -0.10f}, {0.0f, -0.0008f}, 5);
  FeatureClusterer c;
  MeasurementScan scan;
  {
    kestrel::test::AllocGuard guard;
    c.run(pts.data(), pts.size(), 1.0f / 30, params(0.16f, 0.0014f), scan);
    CHECK(guard.count() == 0);
  }
  CHECK(scan.z.size() == 1);
  c.run(pts.data(), pts.size(), 1.0f / 30, params(0.16f, 0.0f), scan);  // tol 0: far link off
  CHECK(scan.z.size() == 2);
}

TEST_CASE("Clustering: box_weight moves the measurement from the centroid to the extent's midpoint", "[frontend][cluster]") {
  // A box seen from behind: 12 features crowd on its near face (y 0.06), 4 on its far end
  // (y -0.02), all linked. The centroid lies near the dense face; the midpoint of the extent
  // does not depend on where the texture is.
  std::vector<ClusterInput> pts;
  patch(pts, {0.0f, 0.06f}, {0.0f, 0.001f}, 12);
  patch(pts, {0.0f, -0.02f}, {0.0f, 0.001f}, 4);
  for (float y = 0.04f; y > -0.01f; y -= 0.025f) pts.push_back({{0.0f, y}, {0.0f, 0.001f}});  // the link
  FeatureClusterer c;
  MeasurementScan scan;
  Eigen::Vector2f mean = Eigen::Vector2f::Zero();
  for (const auto& p : pts) mean += p.pos;
  mean /= static_cast<float>(pts.size());
  for (const float w : {0.0f, 0.5f, 1.0f}) {
    ClusterParams p = params(0.0f, 0.0f);
    p.box_weight = w;
    c.run(pts.data(), pts.size(), 1.0f / 30, p, scan);
    REQUIRE(scan.z.size() == 1);
    const Box& b = scan.z[0].box;
    const Eigen::Vector2f mid(0.5f * (b.x0 + b.x1), 0.5f * (b.y0 + b.y1));
    REQUIRE((mid - mean).norm() > 0.01f);  // the two differ here
    CHECK((scan.z[0].pos - (mean + w * (mid - mean))).norm() < 1e-5f);
    CHECK(scan.z[0].vel.y() == Approx(0.03f).margin(1e-5));  // the velocity stays the mean flow
  }
}
