#include "clic/estimator/sensor_clocks.h"

#include <algorithm>

namespace clic::estimator {

SensorClocks::Stamp SensorClocks::Observe(const std::string& sensor, int64_t t_ns, int64_t jump_ns, int64_t* from_ns) {
  const auto last = newest_.find(sensor);
  const bool back = last != newest_.end() && t_ns < last->second - jump_ns;
  Stamp result = Stamp::kOk;
  if (stale_.count(sensor)) {
    if (!back) return Stamp::kStale;
    stale_.erase(sensor);  // its time has gone back too: part of the new run
  } else if (back) {
    *from_ns = last->second;
    for (const auto& [name, stamp] : newest_) {
      if (name != sensor) stale_.insert(name);
    }
    result = Stamp::kWentBack;
  }
  // Small steps back are out-of-order messages (the estimator drops them): the newest stays.
  if (back || last == newest_.end()) newest_[sensor] = t_ns;
  else last->second = std::max(last->second, t_ns);
  return result;
}

}  // namespace clic::estimator
