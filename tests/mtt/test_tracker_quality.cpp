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

namespace {

// B: two targets crossing at the centre (67 deg between their velocities).
double scenario_b(int seeds) {
  int kept = 0;
  for (int s = 1; s <= seeds; ++s) {
    SceneConfig cfg;
    cfg.seed = static_cast<std::uint32_t>(1000 + s);
    cfg.scans = 120;
    const std::vector<Trajectory> tg = {constant_velocity({-0.3, -0.2}, {0.15, 0.1}),
                                        constant_velocity({-0.3, 0.2}, {0.15, -0.1})};
    const SceneResult r = run_scene(test_params(), cfg, tg);
    const bool ok = r.mot.id_switches == 0 && r.hyps_per_object[0] == 1 && r.hyps_per_object[1] == 1;
    if (!ok && std::getenv("VERBOSE"))
      std::printf("B seed %d: idsw %zu hyps %zu %zu frag %zu fp %zu fn %zu\n", s, r.mot.id_switches, r.hyps_per_object[0],
                  r.hyps_per_object[1], r.mot.fragmentations, r.mot.false_positives, r.mot.misses);
    kept += ok ? 1 : 0;
  }
  const double frac = static_cast<double>(kept) / seeds;
  std::printf("B over %d seeds: IDs kept through the crossing in %.1f %%\n", seeds, 100.0 * frac);
  return frac;
}

// C: one target on a square path (90 deg turns), speed 0.1 per second, 4 s per side.
Trajectory square_path(double half, double speed) {
  return [=](double t, Eigen::Vector2d& p) {
    const Eigen::Vector2d c[4] = {{-half, -half}, {half, -half}, {half, half}, {-half, half}};
    const double side_t = 2.0 * half / speed;
    const double u = std::fmod(t, 4.0 * side_t);
    const int k = static_cast<int>(u / side_t);
    const double f = (u - k * side_t) / side_t;
    p = c[k] + f * (c[(k + 1) % 4] - c[k]);
    return true;
  };
}

int scenario_c(int seeds, double speed = 0.1) {
  int survived = 0;
  for (int s = 1; s <= seeds; ++s) {
    SceneConfig cfg;
    cfg.seed = static_cast<std::uint32_t>(2000 + s);
    cfg.scans = static_cast<int>(30.0 * (4 * 0.4 / speed + 1.0));  // a full loop (four turns) and the first side again
    const SceneResult r = run_scene(test_params(), cfg, {square_path(0.2, speed)});
    // One ID from first match to the end, and matched in (almost) every frame after that.
    const double matched = static_cast<double>(r.mot.matches) / static_cast<double>(cfg.scans - r.mean_frames_to_good);
    const bool ok = r.hyps_per_object[0] == 1 && r.mot.id_switches == 0 && matched >= 0.97;
    if (!ok) std::printf("C seed %d: ids %zu idsw %zu matched %.3f\n", s, r.hyps_per_object[0], r.mot.id_switches, matched);
    survived += ok ? 1 : 0;
  }
  std::printf("C over %d seeds: the track survived all four turns with one ID in %d\n", seeds, survived);
  return survived;
}

}  // namespace

TEST_CASE("B: two crossing targets keep their IDs", "[mtt][quality]") { CHECK(scenario_b(20) >= 0.9); }
TEST_CASE("B (long): crossing targets, 200 seeds", "[mtt][quality][.long]") { CHECK(scenario_b(200) >= 0.9); }

TEST_CASE("C: a target turning 90 deg at the corners of a square keeps its track", "[mtt][quality]") {
  CHECK(scenario_c(5) == 5);
}
TEST_CASE("C (long): square path, 50 seeds", "[mtt][quality][.long]") { CHECK(scenario_c(50) == 50); }

TEST_CASE("D: a target leaves the view, another enters: old track removed within T, new ID", "[mtt][quality]") {
  for (int s = 1; s <= 5; ++s) {
    SceneConfig cfg;
    cfg.seed = static_cast<std::uint32_t>(3000 + s);
    cfg.scans = 180;
    const TrackerParams params = test_params();
    // Target 1 leaves through the right edge (x = 0.6) at t = 2 s; target 2 enters at t = 3 s.
    const std::vector<Trajectory> tg = {constant_velocity({0.3, 0.0}, {0.15, 0.0}),
                                        constant_velocity({-0.6, 0.1}, {0.15, 0.0}, 3.0)};
    std::uint32_t old_id = 0, new_id = 0;
    int last_visible_1 = -1, old_gone_at = -1;
    run_scene(params, cfg, tg, [&](int k, const kestrel::algo::TrackList& out, const std::vector<kestrel::test::MotPoint>& truth) {
      bool vis1 = false, vis2 = false;
      for (const auto& g : truth) {
        vis1 |= g.id == 1;
        vis2 |= g.id == 2;
      }
      if (vis1) last_visible_1 = k;
      bool old_present = false;
      for (const auto& t : out.tracks) {
        if (t.id == 0) continue;
        const double d1 = vis1 ? std::hypot(t.pos.x() - truth[0].x, t.pos.y() - truth[0].y) : 1e9;
        if (vis1 && d1 < 0.03 && old_id == 0) old_id = t.id;
        if (t.id == old_id) old_present = true;
        if (vis2 && t.id != old_id && new_id == 0) {
          for (const auto& g : truth)
            if (g.id == 2 && std::hypot(t.pos.x() - g.x, t.pos.y() - g.y) < 0.03) new_id = t.id;
        }
      }
      if (old_id != 0 && !old_present && old_gone_at < 0) old_gone_at = k;
    });
    INFO("seed " << s << " old id " << old_id << " new id " << new_id << " last visible " << last_visible_1
                 << " removed at " << old_gone_at);
    REQUIRE(old_id != 0);
    REQUIRE(old_gone_at >= last_visible_1 - 2);  // removed at the exit (its estimate may cross the edge first)
    CHECK((old_gone_at - last_visible_1) / cfg.rate_hz <= params.track_timeout_s);
    CHECK(new_id != 0);
    CHECK(new_id != old_id);
    CHECK(new_id > old_id);  // IDs are issued in increasing order and never reused
  }
}

TEST_CASE("F: 50 clutter points per scan and no target give no good track", "[mtt][quality]") {
  std::size_t ids = 0, born = 0;
  for (int s = 1; s <= 5; ++s) {
    SceneConfig cfg;
    cfg.seed = static_cast<std::uint32_t>(4000 + s);
    cfg.clutter = 50;
    const SceneResult r = run_scene(test_params(), cfg, {});
    ids += r.ids_issued;
    born += r.stats.tracks_born;
  }
  std::printf("F over 5 seeds x 300 scans: %zu tentative tracks born, %zu good\n", born, ids);
  CHECK(ids == 0);
}

TEST_CASE("F (long): 50 clutter points, 40 seeds", "[mtt][quality][.long]") {
  std::size_t ids = 0;
  for (int s = 1; s <= 40; ++s) {
    SceneConfig cfg;
    cfg.seed = static_cast<std::uint32_t>(5000 + s);
    cfg.clutter = 50;
    ids += run_scene(test_params(), cfg, {}).ids_issued;
  }
  CHECK(ids == 0);
}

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

TEST_CASE("tune", "[.tune]") {
  auto env = [](const char* n, double d) { return std::getenv(n) ? std::atof(std::getenv(n)) : d; };
  TrackerParams p = test_params();
  p.good_min_age_s = env("AGE", p.good_min_age_s);
  p.init_cov_scale = env("ICS", p.init_cov_scale);
  p.min_init_score = static_cast<std::size_t>(env("MIS", static_cast<double>(p.min_init_score)));
  p.good_inlier_ratio = env("GR", p.good_inlier_ratio);
  p.process_noise = env("Q", p.process_noise);
  p.gate = env("GATE", p.gate);
  p.max_speed = env("MS", p.max_speed);
  p.window_scans = static_cast<std::size_t>(env("WIN", static_cast<double>(p.window_scans)));
  p.init_max_chi2_per_dof = env("CHI", p.init_max_chi2_per_dof);
  double mota = 0, ttg = 0; std::size_t fg = 0, idsw = 0, fids = 0, born = 0;
  for (int s = 1; s <= 30; ++s) {
    SceneConfig cfg; cfg.seed = static_cast<std::uint32_t>(s);
    auto r = run_scene(p, cfg, five_cv_targets(cfg.seed));
    mota += r.mot.mota / 30; ttg += r.mean_frames_to_good / 30; fg += r.false_good_tracks; idsw += r.mot.id_switches;
    SceneConfig f; f.seed = static_cast<std::uint32_t>(100 + s); f.clutter = 50;
    auto rf = run_scene(p, f, {});
    fids += rf.ids_issued; born += rf.stats.tracks_born;
  }
  std::printf("A: MOTA %.4f ttg %.2f false %zu idsw %zu | F: good %zu born %zu\n", mota, ttg, fg, idsw, fids, born);
}
TEST_CASE("debug F", "[.debug]") {
  SceneConfig f; f.seed = 101; f.clutter = 50;
  std::uint32_t last_id = 0;
  run_scene(test_params(), f, {}, [&](int k, const kestrel::algo::TrackList& out, const std::vector<kestrel::test::MotPoint>&) {
    for (const auto& t : out.tracks) {
      if (t.id > last_id || (t.id == 0 && t.age_s < 0.5 && false)) {
        last_id = std::max(last_id, t.id);
        std::printf("k=%d new id %u pos %.3f,%.3f vel %.3f,%.3f ratio %.2f age %.3f sd %.4f\n", k, t.id, t.pos.x(), t.pos.y(), t.vel.x(), t.vel.y(), t.inlier_ratio, t.age_s, std::sqrt(t.cov(0,0)));
      }
    }
  });
}
TEST_CASE("C fast", "[.tune]") { scenario_c(50, 0.2); scenario_c(50, 0.3); }
TEST_CASE("debug C", "[.debug]") {
  SceneConfig cfg; cfg.seed = 2001; cfg.scans = 300;
  run_scene(test_params(), cfg, {square_path(0.2, 0.2)}, [&](int k, const kestrel::algo::TrackList& out, const std::vector<kestrel::test::MotPoint>& truth) {
    bool odd = out.tracks.size() != 1 || out.tracks[0].id != 1 || !out.tracks[0].good; if (!odd) return;
    std::printf("k=%d truth %.3f,%.3f:", k, truth[0].x, truth[0].y);
    for (const auto& t : out.tracks) std::printf(" [%u%s %.3f,%.3f v%.3f,%.3f r%.2f su%.2f sd%.4f]", t.id, t.good ? "G" : "", t.pos.x(), t.pos.y(), t.vel.x(), t.vel.y(), t.inlier_ratio, t.since_update_s, std::sqrt(t.cov(0,0)));
    std::printf("\n");
  });
}
