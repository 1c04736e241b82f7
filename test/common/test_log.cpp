#include "clic/common/log.h"

#include <gtest/gtest.h>

#include <vector>

#include "clic/common/time.h"

namespace clic {
namespace {

class RecordingSink : public LogSink {
 public:
  void Write(LogLevel level, std::string_view message) override {
    lines.emplace_back(level, std::string(message));
  }
  std::vector<std::pair<LogLevel, std::string>> lines;
};

TEST(Logger, FiltersByLevelAndFormatsArguments) {
  auto sink = std::make_shared<RecordingSink>();
  Logger log(sink, LogLevel::kInfo);
  log.Debug("hidden ", 1);
  log.Info("scan ", 42, " has ", 3.5, " s");
  log.Error("bad");
  ASSERT_EQ(sink->lines.size(), 2u);
  EXPECT_EQ(sink->lines[0].first, LogLevel::kInfo);
  EXPECT_EQ(sink->lines[0].second, "scan 42 has 3.5 s");
  EXPECT_EQ(sink->lines[1].first, LogLevel::kError);
}

TEST(Logger, LogOnceLogsEachKeyOnceAcrossCopies) {
  auto sink = std::make_shared<RecordingSink>();
  Logger log(sink);
  const Logger copy = log;
  EXPECT_TRUE(log.LogOnce(LogLevel::kWarn, "no-time-field", "cloud has no per-point time"));
  EXPECT_FALSE(copy.LogOnce(LogLevel::kWarn, "no-time-field", "cloud has no per-point time"));
  EXPECT_TRUE(copy.LogOnce(LogLevel::kWarn, "other", "another cause"));
  EXPECT_EQ(sink->lines.size(), 2u);
}

TEST(Time, ConversionsKeepNanosecondsOfUnixStamps) {
  const int64_t t = 1403636580838555648LL;  // a EuRoC stamp
  EXPECT_EQ(SecToNs(NsToSec(t)) / 1000, t / 1000);  // double keeps ~0.2 us at 1.4e9 s
  EXPECT_EQ(SecToNs(0.03), 30000000);
  EXPECT_EQ(SecToNs(-1.5), -1500000000);
  EXPECT_DOUBLE_EQ(NsToSec(1500000000), 1.5);
}

}  // namespace
}  // namespace clic
