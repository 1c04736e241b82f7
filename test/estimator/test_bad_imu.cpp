// Robustness (issue 10): IMU samples no estimate can use -- NaN or infinite values, no stamp,
// saturated, not newer than the previous one -- are dropped, each cause reported once, and the
// good samples around them are taken as before.
#include <gtest/gtest.h>

#include <limits>
#include <string>
#include <vector>

#include "clic/common/config.h"
#include "clic/estimator/estimator.h"
#include "clic/estimator/options_io.h"

namespace clic {
namespace {

class RecordingSink : public LogSink {
 public:
  void Write(LogLevel level, std::string_view message) override {
    if (level >= LogLevel::kWarn) warnings.emplace_back(message);
  }
  std::vector<std::string> warnings;
};

int Count(const std::vector<std::string>& lines, const std::string& word) {
  int n = 0;
  for (const std::string& l : lines) n += l.find(word) != std::string::npos ? 1 : 0;
  return n;
}

TEST(BadImuSamples, AreDroppedWithOneReportPerCause) {
  const Config cfg = Config::FromFile(std::string(CLIC_SOURCE_DIR) + "/config/lvi/clio.yaml");
  auto sink = std::make_shared<RecordingSink>();
  estimator::Estimator est(estimator::LoadEstimatorOptions(cfg), Logger(sink, LogLevel::kInfo));
  const Eigen::Vector3d still_accel(0.0, 0.0, 9.81), zero = Eigen::Vector3d::Zero();
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  int64_t t = 1000000000000LL;
  const int64_t dt = 2000000;  // 500 Hz
  int bad = 0;
  for (int k = 0; k < 200; ++k, t += dt) {
    est.AddImu({t, zero, still_accel});  // good
    switch (k % 20) {
      case 3: est.AddImu({t + 1, Eigen::Vector3d(nan, 0, 0), still_accel}); ++bad; break;
      case 5: est.AddImu({t + 1, zero, Eigen::Vector3d(0, inf, 9.81)}); ++bad; break;
      case 7: est.AddImu({0, zero, still_accel}); ++bad; break;
      case 9: est.AddImu({t + 1, Eigen::Vector3d(40.0, 0, 0), still_accel}); ++bad; break;   // > 2000 deg/s
      case 11: est.AddImu({t + 1, zero, Eigen::Vector3d(0, 0, 160.0)}); ++bad; break;        // > 16 g
      case 13: est.AddImu({t - dt, zero, still_accel}); ++bad; break;                          // older
      case 15: est.AddImu({t, zero, still_accel}); ++bad; break;                               // duplicate
      default: break;
    }
  }
  EXPECT_EQ(est.DroppedImu(), bad);  // every bad one, none of the 200 good ones
  for (const std::string& l : sink->warnings) std::printf("%s\n", l.c_str());
  EXPECT_EQ(Count(sink->warnings, "NaN or infinite"), 1);
  EXPECT_EQ(Count(sink->warnings, "no clock"), 1);
  EXPECT_EQ(Count(sink->warnings, "saturated"), 1);
  EXPECT_EQ(Count(sink->warnings, "not newer"), 1);
  EXPECT_EQ(sink->warnings.size(), 4u);
}

}  // namespace
}  // namespace clic
