#include "clic/ros/rosconsole_sink.h"

#include <ros/console.h>

namespace clic::ros_shell {

void RosconsoleSink::Write(LogLevel level, std::string_view message) {
  const int n = static_cast<int>(message.size());
  const char* text = message.data();
  switch (level) {
    case LogLevel::kDebug: ROS_DEBUG_NAMED("core", "%.*s", n, text); break;
    case LogLevel::kInfo: ROS_INFO_NAMED("core", "%.*s", n, text); break;
    case LogLevel::kWarn: ROS_WARN_NAMED("core", "%.*s", n, text); break;
    case LogLevel::kError: ROS_ERROR_NAMED("core", "%.*s", n, text); break;
  }
}

Logger MakeRosLogger(LogLevel min_level) {
  return Logger(std::make_shared<RosconsoleSink>(), min_level);
}

}  // namespace clic::ros_shell
