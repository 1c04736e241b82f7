#include <gtest/gtest.h>
#include <ros/console.h>

#include <string>
#include <vector>

#include "clic/ros/rosconsole_sink.h"
#include "clic/ros/time_conversions.h"

namespace clic::ros_shell {
namespace {

TEST(RosTime, ConversionIsExactInNanoseconds) {
  const int64_t t_ns = 1403636580838555648LL;
  const ros::Time t = FromNs(t_ns);
  EXPECT_EQ(t.sec, 1403636580u);
  EXPECT_EQ(t.nsec, 838555648u);
  EXPECT_EQ(ToNs(t), t_ns);
}

/// Captures what reaches rosconsole.
class Capture : public ros::console::LogAppender {
 public:
  void log(ros::console::Level level, const char* str, const char*, const char*, int) override {
    lines.emplace_back(level, str);
  }
  std::vector<std::pair<ros::console::Level, std::string>> lines;
};

TEST(RosconsoleSink, ForwardsEachLevelToRosconsole) {
  ros::console::set_logger_level(ROSCONSOLE_DEFAULT_NAME ".core", ros::console::levels::Debug);
  ros::console::notifyLoggerLevelsChanged();
  Capture capture;
  ros::console::register_appender(&capture);
  Logger log = MakeRosLogger(LogLevel::kDebug);
  log.Debug("debug ", 1);
  log.Info("info ", 2);
  log.Warn("warn ", 3);
  log.Error("error ", 4);
  ros::console::deregister_appender(&capture);
  ASSERT_EQ(capture.lines.size(), 4u);
  EXPECT_EQ(capture.lines[0], std::make_pair(ros::console::levels::Debug, std::string("debug 1")));
  EXPECT_EQ(capture.lines[1], std::make_pair(ros::console::levels::Info, std::string("info 2")));
  EXPECT_EQ(capture.lines[2], std::make_pair(ros::console::levels::Warn, std::string("warn 3")));
  EXPECT_EQ(capture.lines[3], std::make_pair(ros::console::levels::Error, std::string("error 4")));
}

}  // namespace
}  // namespace clic::ros_shell
