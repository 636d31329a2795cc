// kestrel-replay --log: placeholder until app/core's Application exists (see log_replay.h).
#include <string>

int kestrel_replay_log_main(const std::string& log, const std::string& out, std::string& err) {
  (void)log;
  (void)out;
  err = "--log replay needs app/core's Application, which this build does not have yet";
  return 1;
}
