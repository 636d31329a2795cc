// Scenario files for kestrel-sim (hal/sim): YAML read with cv::FileStorage at init (hal/ may
// use exceptions; cv::Exception is caught and reported). A scenario sets the world
// (structures, scattered trees/boxes, targets and their routes), the vehicle, camera, FCU,
// UART, fault windows, the run duration and the documented pass criteria. Every key is
// documented in app/sim/scenarios/README.md; an unknown key or a bad value is an error naming
// the key path (e.g. "targets[1].route.kind: unknown value 'circle' (expected ...)").
// Allocates (strings, error list); never called in the loop.
#pragma once
#include <string>
#include <vector>

#include "hal/sim/simulator.h"

namespace kestrel::hal::sim {

// Pass criteria; a negative value means "not checked".
struct PassCriteria {
  double max_lost_s = -1;          // time the followed target is not tracked (after acquisition)
  double follow_rms_max = -1;      // |eps^v - eps_d| RMS (normalized virtual image plane)
  double follow_max_max = -1;      // its maximum
  double yaw_rms_max = -1;         // yaw error RMS, rad, outside turn_exclusion_s after each turn
  double mota_min = -1;            // CLEAR-MOT accuracy over all targets
  double max_id_switches = -1;     // ID switches of the followed target
  double max_switches_to_other = -1; // times Kestrel's followed track went onto another target
  double max_overruns = -1;        // task budget overruns
  double max_heap_after_init = -1; // heap allocations after init
  double min_speedup = -1;         // sim speed as a multiple of real time (timing.json only)
};

struct Scenario {
  std::string name;
  std::string description;
  std::string source_path;
  double duration_s = 60;
  double settle_s = 5;            // metrics start after this (acquisition time)
  double turn_exclusion_s = 3;    // yaw error ignored this long after each target turn
  std::string app_config;         // Kestrel app YAML (relative to the scenario file); empty: defaults
  double height_sp_m = -1;        // overrides the controller's height setpoint when >= 0
  SimConfig sim;
  PassCriteria pass;
};

// Resolves NAME (bundled: <scenario_dir>/NAME.yaml) or a file path, then loads it.
// errors: one line per problem, each naming the key.
bool load_scenario(const std::string& name_or_file, const std::string& scenario_dir, Scenario& out,
                   std::vector<std::string>& errors);

}  // namespace kestrel::hal::sim
