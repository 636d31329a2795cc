// kestrel-sim --suite: every bundled scenario x a list of seeds at full length, run as child
// kestrel-sim processes (one per core), then one table on stdout and suite.json with the
// per-run figures and the totals. This is the figure changes of behaviour are judged by.
// Host tool: allocates, forks, reads files; never part of the loop.
#pragma once
#include <string>
#include <vector>

namespace kestrel::app::sim {

struct SuiteOptions {
  std::string self_exe;                  // this kestrel-sim binary (the children run it)
  std::string scenario_dir;              // bundled scenarios (*.yaml)
  std::vector<std::string> scenarios;    // empty: every bundled scenario
  std::vector<long long> seeds{1, 2, 3};
  int jobs = 0;                          // 0: one per online CPU
  std::string out = "out/suite";
  std::string config;                    // Kestrel YAML passed to every run (empty: defaults)
  std::string known_gaps;                // file listing the runs not expected to pass (optional)
  std::string markdown;                  // also write the table as Markdown here (docs/results.md)
  std::string command;                   // the command line, quoted in the Markdown
};

// The bundled scenario names (NAME of every NAME.yaml in dir), sorted.
std::vector<std::string> bundled_scenarios(const std::string& dir);

// Returns 0 when every run completed (pass or fail) and wrote its summary, 2 otherwise; with a
// known-gaps file, 1 when a run outside that list failed its scenario's criteria.
int run_suite(const SuiteOptions& opt);

}  // namespace kestrel::app::sim
