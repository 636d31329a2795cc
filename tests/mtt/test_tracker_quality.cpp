// Seeded Monte-Carlo quality tests of the R-RANSAC tracker (scenarios A-F of issue 4).
// The default run uses a few seeds; `[.long]` runs the full Monte-Carlo.
#include <catch2/catch.hpp>

#include <cstdio>
#include <cstdlib>

#include "tests/mtt/mtt_scene.h"

using namespace kestrel::test::mtt;
using kestrel::test::MotSummary;

namespace {

std::vector<Trajectory> five_cv_targets(std::uint32_t seed) {
  std::mt19937 rng(seed * 7919u + 13u);
  std::uniform_real_distribution<double> pos(-0.3, 0.3), ang(0, 2 * M_PI), speed(0.02, 0.06);
  std::vector<Trajectory> t;
  for (int i = 0; i < 5; ++i) {
    const double a = ang(rng), s = speed(rng);
    t.push_back(constant_velocity({pos(rng), pos(rng) * 0.75}, {s * std::cos(a), s * std::sin(a)}));
  }
  return t;
}

void scenario_a(int seeds, bool print) {
  double mota_sum = 0, ttg_sum = 0;
  std::size_t idsw_total = 0, false_total = 0, scans_total = 0;
  for (int s = 1; s <= seeds; ++s) {
    SceneConfig cfg;
    cfg.seed = static_cast<std::uint32_t>(s);
    const SceneResult r = run_scene(test_params(), cfg, five_cv_targets(cfg.seed));
    if (print)
      std::printf("A seed %d: MOTA %.4f MOTP %.4f idsw %zu frag %zu fp %zu fn %zu ttg %.2f false_good %zu ids %zu\n", s,
                  r.mot.mota, r.mot.motp, r.mot.id_switches, r.mot.fragmentations, r.mot.false_positives, r.mot.misses,
                  r.mean_frames_to_good, r.false_good_tracks, r.ids_issued);
    CHECK(r.mot.mota >= 0.95);
    CHECK(r.mot.id_switches <= 2);
    CHECK(r.never_tracked == 0);
    mota_sum += r.mot.mota;
    ttg_sum += r.mean_frames_to_good;
    idsw_total += r.mot.id_switches;
    false_total += r.false_good_tracks;
    scans_total += static_cast<std::size_t>(cfg.scans);
  }
  const double mean_ttg = ttg_sum / seeds;
  const double false_per_1000 = 1000.0 * static_cast<double>(false_total) / static_cast<double>(scans_total);
  std::printf("A over %d seeds: mean MOTA %.4f, ID switches %zu, mean time to good %.2f scans, false good %.2f / 1000 scans\n",
              seeds, mota_sum / seeds, idsw_total, mean_ttg, false_per_1000);
  CHECK(mean_ttg <= 10.0);
  CHECK(false_per_1000 <= 1.0);
}

}  // namespace

TEST_CASE("A: five constant-velocity targets in clutter", "[mtt][quality]") { scenario_a(4, true); }
TEST_CASE("A (long): five constant-velocity targets in clutter, 40 seeds", "[mtt][quality][.long]") { scenario_a(40, true); }
TEST_CASE("debug A", "[.debug]") {
  SceneConfig cfg;
  cfg.seed = static_cast<std::uint32_t>(std::getenv("SEED") ? std::atoi(std::getenv("SEED")) : 4);
  auto tg = five_cv_targets(cfg.seed);
  run_scene(test_params(), cfg, tg, [&](int k, const kestrel::algo::TrackList& out, const std::vector<kestrel::test::MotPoint>& truth) {
    bool bad = false;
    for (const auto& g : truth) {
      double best = 1e9;
      for (const auto& t : out.tracks) if (t.good) best = std::min(best, std::hypot(t.pos.x() - g.x, t.pos.y() - g.y));
      if (best > 0.03 && k > 10) bad = true;
    }
    for (const auto& t : out.tracks) {
      if (!t.good) continue;
      double best = 1e9;
      for (const auto& g : truth) best = std::min(best, std::hypot(t.pos.x() - g.x, t.pos.y() - g.y));
      if (best > 0.03) bad = true;
    }
    if (!bad) return;
    std::printf("k=%d truth:", k);
    for (const auto& g : truth) std::printf(" (%u %.3f,%.3f)", g.id, g.x, g.y);
    std::printf("\n   tracks:");
    for (const auto& t : out.tracks) std::printf(" [%u%s %.3f,%.3f v%.3f,%.3f r%.2f su%.2f sd%.4f]", t.id, t.good ? "G" : "", t.pos.x(), t.pos.y(), t.vel.x(), t.vel.y(), t.inlier_ratio, t.since_update_s, std::sqrt(t.cov(0,0)));
    std::printf("\n");
  });
}
