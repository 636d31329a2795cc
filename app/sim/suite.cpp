#include "app/sim/suite.h"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <opencv2/core.hpp>

namespace kestrel::app::sim {
namespace {

struct RunSpec {
  std::string scenario;
  long long seed = 0;
  std::string dir;
};

struct RunResult {
  bool ok = false;  // the child exited 0 or 1 and wrote a readable summary.json
  int exit_code = -1;
  bool pass = false;
  bool known_gap = false;
  double duration_s = 0, lost_s = 0, rms = 0, max = 0, yaw_rms = 0;
  int id_switches = 0;
  long long heap = 0, overruns = 0;
  std::string failed;  // names of the failed checks
};

// "scenario [seed ...]" per line, '#' comments; no seeds: every seed of that scenario.
std::map<std::string, std::set<long long>> read_gaps(const std::string& path, bool& ok) {
  std::map<std::string, std::set<long long>> gaps;
  ok = true;
  if (path.empty()) return gaps;
  std::ifstream f(path);
  if (!f) {
    ok = false;
    return gaps;
  }
  std::string line;
  while (std::getline(f, line)) {
    if (const auto h = line.find('#'); h != std::string::npos) line.resize(h);
    std::istringstream is(line);
    std::string name;
    if (!(is >> name)) continue;
    auto& seeds = gaps[name];
    long long s;
    while (is >> s) seeds.insert(s);
  }
  return gaps;
}

bool is_gap(const std::map<std::string, std::set<long long>>& gaps, const RunSpec& r) {
  const auto it = gaps.find(r.scenario);
  return it != gaps.end() && (it->second.empty() || it->second.count(r.seed) != 0);
}

pid_t spawn(const SuiteOptions& opt, const RunSpec& r) {
  std::filesystem::create_directories(r.dir);
  const std::string seed = std::to_string(r.seed);
  const std::string log = r.dir + "/stdout.txt";
  const pid_t pid = ::fork();
  if (pid != 0) return pid;
  if (std::FILE* f = std::freopen(log.c_str(), "w", stdout); f == nullptr) _exit(3);
  ::dup2(STDOUT_FILENO, STDERR_FILENO);
  std::vector<const char*> argv{opt.self_exe.c_str(), "--scenario", r.scenario.c_str(), "--seed", seed.c_str(),
                                "--out", r.dir.c_str(), "--no-video"};
  if (!opt.config.empty()) {
    argv.push_back("--config");
    argv.push_back(opt.config.c_str());
  }
  argv.push_back(nullptr);
  ::execv(opt.self_exe.c_str(), const_cast<char* const*>(argv.data()));
  _exit(3);
}

void read_result(const RunSpec& r, RunResult& res) {
  const std::string path = r.dir + "/summary.json";
  if (!std::filesystem::exists(path)) return;
  try {
    cv::FileStorage fs(path, cv::FileStorage::READ | cv::FileStorage::FORMAT_JSON);
    if (!fs.isOpened()) return;
    res.duration_s = static_cast<double>(fs["duration_s"]);
    res.lost_s = static_cast<double>(fs["time_lost_s"]);
    res.rms = static_cast<double>(fs["follow_error_rms"]);
    res.max = static_cast<double>(fs["follow_error_max"]);
    res.yaw_rms = static_cast<double>(fs["yaw_error_rms"]);
    res.id_switches = static_cast<int>(fs["followed_id_switches"]);
    res.heap = static_cast<long long>(static_cast<double>(fs["heap_allocs_after_init"]));
    const cv::FileNode pass = fs["pass"];
    res.pass = pass.isInt() ? static_cast<int>(pass) != 0 : static_cast<std::string>(pass) == "true";
    for (const auto& c : fs["checks"]) {
      const cv::FileNode p = c["pass"];
      const bool ok = p.isInt() ? static_cast<int>(p) != 0 : static_cast<std::string>(p) == "true";
      if (ok) continue;
      if (!res.failed.empty()) res.failed.push_back(',');
      res.failed.append(static_cast<std::string>(c["name"]));
    }
  } catch (const cv::Exception&) {
    return;
  }
  const std::string tpath = r.dir + "/timing.json";
  try {
    cv::FileStorage ts(tpath, cv::FileStorage::READ | cv::FileStorage::FORMAT_JSON);
    if (ts.isOpened()) res.overruns = static_cast<long long>(static_cast<double>(ts["deadline_overruns"]));
  } catch (const cv::Exception&) {
  }
  res.ok = true;
}

}  // namespace

std::vector<std::string> bundled_scenarios(const std::string& dir) {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    if (e.path().extension() == ".yaml") out.push_back(e.path().stem().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

int run_suite(const SuiteOptions& opt) {
  std::vector<std::string> names = opt.scenarios.empty() ? bundled_scenarios(opt.scenario_dir) : opt.scenarios;
  if (names.empty()) {
    std::fprintf(stderr, "kestrel-sim --suite: no scenarios in %s\n", opt.scenario_dir.c_str());
    return 2;
  }
  bool gaps_ok = true;
  const auto gaps = read_gaps(opt.known_gaps, gaps_ok);
  if (!gaps_ok) {
    std::fprintf(stderr, "kestrel-sim --suite: cannot read the known-gaps file %s\n", opt.known_gaps.c_str());
    return 2;
  }
  std::vector<RunSpec> runs;
  for (const auto& n : names) {
    for (long long s : opt.seeds) runs.push_back({n, s, opt.out + "/" + n + "-s" + std::to_string(s)});
  }
  std::vector<RunResult> res(runs.size());
  long jobs = opt.jobs > 0 ? opt.jobs : ::sysconf(_SC_NPROCESSORS_ONLN);
  jobs = std::max(1L, jobs);
  std::map<pid_t, std::size_t> live;
  std::size_t next = 0, done = 0;
  std::printf("kestrel-sim --suite: %zu scenarios x %zu seeds = %zu runs, %ld at a time, out %s\n", names.size(),
              opt.seeds.size(), runs.size(), jobs, opt.out.c_str());
  std::fflush(stdout);
  while (done < runs.size()) {
    while (next < runs.size() && static_cast<long>(live.size()) < jobs) {
      const pid_t pid = spawn(opt, runs[next]);
      if (pid < 0) {
        std::fprintf(stderr, "kestrel-sim --suite: fork failed\n");
        return 2;
      }
      live[pid] = next++;
    }
    int status = 0;
    const pid_t pid = ::wait(&status);
    if (pid < 0) break;
    const auto it = live.find(pid);
    if (it == live.end()) continue;
    const std::size_t i = it->second;
    live.erase(it);
    ++done;
    res[i].exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
    if (res[i].exit_code == 0 || res[i].exit_code == 1) read_result(runs[i], res[i]);
    res[i].known_gap = is_gap(gaps, runs[i]);
    std::printf("  [%zu/%zu] %s seed %lld: %s\n", done, runs.size(), runs[i].scenario.c_str(), runs[i].seed,
                !res[i].ok ? "CRASHED" : res[i].pass ? "pass" : "fail");
    std::fflush(stdout);
  }

  // Table and totals.
  int passed = 0, crashed = 0, unexpected = 0;
  double lost = 0;
  long long switches = 0, overruns = 0, heap = 0;
  std::printf("\n%-26s %4s %5s %8s %7s %7s %7s %4s %5s  %s\n", "scenario", "seed", "pass", "lost_s", "rms", "max",
              "yaw", "idsw", "ovr", "failed checks");
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const RunResult& r = res[i];
    if (!r.ok) {
      ++crashed;
      std::printf("%-26s %4lld %5s  exit code %d, see %s/stdout.txt\n", runs[i].scenario.c_str(), runs[i].seed, "CRASH",
                  r.exit_code, runs[i].dir.c_str());
      continue;
    }
    passed += r.pass ? 1 : 0;
    if (!r.pass && !r.known_gap) ++unexpected;
    lost += r.lost_s;
    switches += r.id_switches;
    overruns += r.overruns;
    heap += r.heap;
    std::printf("%-26s %4lld %5s %8.2f %7.4f %7.4f %7.3f %4d %5lld  %s%s\n", runs[i].scenario.c_str(), runs[i].seed,
                r.pass ? "yes" : "no", r.lost_s, r.rms, r.max, r.yaw_rms, r.id_switches, r.overruns, r.failed.c_str(),
                !r.pass && r.known_gap ? " (known gap)" : "");
  }
  std::printf("\ntotal: %d of %zu runs pass their scenario's criteria; time lost %.2f s; followed-ID switches %lld; "
              "overruns %lld; heap allocations after init %lld; crashed %d\n",
              passed, runs.size(), lost, switches, overruns, heap, crashed);
  if (!opt.known_gaps.empty()) std::printf("failed outside the known gaps (%s): %d\n", opt.known_gaps.c_str(), unexpected);

  const std::string jpath = opt.out + "/suite.json";
  if (std::FILE* f = std::fopen(jpath.c_str(), "w")) {
    std::fprintf(f, "{\n  \"config\": \"%s\",\n  \"runs\": [", opt.config.empty() ? "defaults" : opt.config.c_str());
    for (std::size_t i = 0; i < runs.size(); ++i) {
      const RunResult& r = res[i];
      std::fprintf(f,
                   "%s\n    {\"scenario\": \"%s\", \"seed\": %lld, \"completed\": %s, \"pass\": %s, \"known_gap\": %s, "
                   "\"duration_s\": %.3f, \"time_lost_s\": %.4f, \"follow_error_rms\": %.6f, \"follow_error_max\": %.6f, "
                   "\"yaw_error_rms\": %.6f, \"followed_id_switches\": %d, \"overruns\": %lld, "
                   "\"heap_allocs_after_init\": %lld, \"failed_checks\": \"%s\"}",
                   i ? "," : "", runs[i].scenario.c_str(), runs[i].seed, r.ok ? "true" : "false", r.pass ? "true" : "false",
                   r.known_gap ? "true" : "false", r.duration_s, r.lost_s, r.rms, r.max, r.yaw_rms, r.id_switches,
                   r.overruns, r.heap, r.failed.c_str());
    }
    std::fprintf(f,
                 "\n  ],\n  \"totals\": {\"runs\": %zu, \"passed\": %d, \"crashed\": %d, \"failed_outside_known_gaps\": %d, "
                 "\"time_lost_s\": %.4f, \"followed_id_switches\": %lld, \"overruns\": %lld, \"heap_allocs_after_init\": %lld}\n}\n",
                 runs.size(), passed, crashed, unexpected, lost, switches, overruns, heap);
    std::fclose(f);
    std::printf("suite.json: %s\n", jpath.c_str());
  }
  if (!opt.markdown.empty()) {
    if (std::FILE* f = std::fopen(opt.markdown.c_str(), "w")) {
      std::fprintf(f, "# Kestrel results\n\n");
      std::fprintf(f, "Written by `%s` (kestrel-sim --suite): every bundled scenario x seeds at full length with %s. "
                      "Deterministic per seed and build: the same command gives the same table.\n\n",
                   opt.command.c_str(), opt.config.empty() ? "the shipped configuration (compiled-in defaults = "
                                                             "app/kestrel/kestrel.example.yaml)" : opt.config.c_str());
      std::fprintf(f, "**%d of %zu runs meet their scenario's own criteria; time lost %.2f s; followed-ID switches %lld; "
                      "heap allocations after init %lld; crashed %d.**\n\n",
                   passed, runs.size(), lost, switches, heap, crashed);
      std::fprintf(f, "| scenario | seed | pass | lost s | follow RMS | follow max | yaw RMS rad | ID switches | overruns | failed checks |\n");
      std::fprintf(f, "|---|---|---|---|---|---|---|---|---|---|\n");
      for (std::size_t i = 0; i < runs.size(); ++i) {
        const RunResult& r = res[i];
        if (!r.ok) {
          std::fprintf(f, "| %s | %lld | CRASH | | | | | | | exit code %d |\n", runs[i].scenario.c_str(), runs[i].seed, r.exit_code);
          continue;
        }
        std::fprintf(f, "| %s | %lld | %s | %.2f | %.4f | %.4f | %.3f | %d | %lld | %s%s |\n", runs[i].scenario.c_str(),
                     runs[i].seed, r.pass ? "yes" : "no", r.lost_s, r.rms, r.max, r.yaw_rms, r.id_switches, r.overruns,
                     r.failed.c_str(), !r.pass && r.known_gap ? " (known gap)" : "");
      }
      std::fprintf(f, "\nOverruns are task-budget overruns on thread CPU time (timing.json); they depend on the host's "
                      "load and are not part of the deterministic figures.\n");
      std::fclose(f);
      std::printf("markdown: %s\n", opt.markdown.c_str());
    }
  }
  if (crashed > 0) return 2;
  return !opt.known_gaps.empty() && unexpected > 0 ? 1 : 0;
}

}  // namespace kestrel::app::sim
