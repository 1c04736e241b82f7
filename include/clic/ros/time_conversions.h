#pragma once
/// ros::Time <-> the core's int64 nanoseconds, exactly (no trip through double).
#include <ros/time.h>

#include <cstdint>

namespace clic::ros_shell {

inline int64_t ToNs(const ros::Time& t) { return static_cast<int64_t>(t.toNSec()); }

inline ros::Time FromNs(int64_t t_ns) {
  ros::Time t;
  t.fromNSec(static_cast<uint64_t>(t_ns));
  return t;
}

}  // namespace clic::ros_shell
