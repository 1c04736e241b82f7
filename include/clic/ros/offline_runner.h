#pragma once
/// clic_offline: reads a bag directly, in timestamp order, through the same core object the live
/// node drives, as fast as the CPU allows; writes the output contract (trajectory.tum,
/// timing.json, config_used.yaml) into the output folder.
#include <atomic>
#include <string>
#include <vector>

#include "clic/common/config.h"
#include "clic/common/log.h"

namespace clic::ros_shell {

struct OfflineOptions {
  std::string config_file;
  std::string bag_file;
  std::string out_dir;
  double start_s = 0.0;      ///< skip this much of the bag
  double duration_s = -1.0;  ///< process at most this much (< 0: all)
  std::vector<std::string> overrides;  ///< --set key=value
  bool progress = true;      ///< progress line on stderr
  bool verbose = false;   ///< print the effective config (it always goes to config_used.yaml)
};

/// Runs the estimator over the bag. Returns 0 on success, non-zero with a logged reason on a bad
/// config, an unreadable bag or missing topics. `stop` (may be null) ends the run early (Ctrl-C),
/// still writing every output.
int RunOffline(const OfflineOptions& options, const Logger& log, const std::atomic<bool>* stop);

}  // namespace clic::ros_shell
