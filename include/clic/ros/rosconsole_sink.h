#pragma once
/// Routes the core's log (clic::Logger) to rosconsole, under the logger name "ros.clic.core".
#include "clic/common/log.h"

namespace clic::ros_shell {

class RosconsoleSink : public LogSink {
 public:
  void Write(LogLevel level, std::string_view message) override;
};

/// A Logger whose sink is rosconsole.
Logger MakeRosLogger(LogLevel min_level = LogLevel::kInfo);

}  // namespace clic::ros_shell
