#pragma once
/// Each sensor's clock as its messages show it: its newest stamp, and its time going back by more
/// than a jump (a bag played again): then every other sensor is stale until its time goes back too.
#include <cstdint>
#include <map>
#include <set>
#include <string>

namespace clic::estimator {

class SensorClocks {
 public:
  enum class Stamp {
    kOk,        ///< in time (small steps back are out-of-order messages: the newest stamp stays)
    kWentBack,  ///< back by more than the jump: a new run starts; every other sensor is now stale
    kStale,     ///< a stale sensor's message from before the jump: to be dropped
  };
  /// A message of `sensor` stamped t_ns; with kWentBack, from_ns is the stamp it went back from.
  Stamp Observe(const std::string& sensor, int64_t t_ns, int64_t jump_ns, int64_t* from_ns);

 private:
  std::map<std::string, int64_t> newest_;  ///< per sensor: its newest stamp
  std::set<std::string> stale_;            ///< sensors whose time has not gone back since the last jump
};

}  // namespace clic::estimator
