// DegeneracyMonitor: one span (one warning, one line when it ends) per stretch of degenerate
// windows, however briefly a passing pillar lifts the ratio; the direction only while degenerate.
#include "clic/estimator/degeneracy_monitor.h"

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "clic/common/time.h"

namespace clic::estimator {
namespace {

class Lines : public LogSink {
 public:
  void Write(LogLevel, std::string_view message) override { lines.emplace_back(message); }
  std::vector<std::string> lines;
};

/// A corridor along x (walls y = +-4, floor and ceiling) and, with `pillar`, a face across it.
lidar::Localizability Window(bool pillar) {
  lidar::PlaneInformation info;
  for (int i = 0; i < 100; ++i) {
    const double x = -20.0 + 0.4 * i;
    info.Add(Eigen::Vector3d(x, 4.0, 0.5), -Eigen::Vector3d::UnitY());
    info.Add(Eigen::Vector3d(x, -4.0, -0.5), Eigen::Vector3d::UnitY());
    info.Add(Eigen::Vector3d(x, 0.3 * (i % 7 - 3), -1.6), Eigen::Vector3d::UnitZ());
  }
  // 40 points on a face across the axis: 40 / 300 of the information, above the 0.02 bound.
  for (int i = 0; pillar && i < 40; ++i) info.Add(Eigen::Vector3d(6.0, 3.0, 0.05 * i - 1.0), -Eigen::Vector3d::UnitX());
  return info.Analyze();
}

struct Monitored {
  std::shared_ptr<Lines> sink = std::make_shared<Lines>();
  DegeneracyMonitor monitor{0.02, 100, Logger(sink, LogLevel::kDebug)};
  Timing timing;
  int64_t t = 0;
  void Step(bool pillar) {
    monitor.Update(Window(pillar), t, t + SecToNs(0.12), 0, &timing);
    t += SecToNs(0.12);
  }
};

TEST(DegeneracyMonitor, AShortRecoveryDoesNotSplitTheSpan) {
  Monitored r;
  for (int i = 0; i < 5; ++i) r.Step(false);
  ASSERT_TRUE(r.monitor.Axis().has_value());
  EXPECT_NEAR(std::abs(r.monitor.Axis()->x()), 1.0, 1e-6);
  for (int i = 0; i < DegeneracyMonitor::kCloseAfterWindows - 1; ++i) r.Step(true);  // a pillar in view
  EXPECT_FALSE(r.monitor.Axis().has_value());  // this window constrains every direction
  for (int i = 0; i < 5; ++i) r.Step(false);
  EXPECT_EQ(r.timing.degenerate_windows, 10);
  ASSERT_EQ(r.timing.degenerate_spans.size(), 1u);
  EXPECT_EQ(r.timing.degenerate_spans[0].begin_ns, 0);
  EXPECT_EQ(r.timing.degenerate_spans[0].end_ns, r.t);
  ASSERT_EQ(r.sink->lines.size(), 1u);  // the warning; the span is still open
  EXPECT_NE(r.sink->lines[0].find("degenerate along (1.00, 0.00, 0.00)"), std::string::npos) << r.sink->lines[0];
}

TEST(DegeneracyMonitor, ASpanEndsAfterTheLidarConstrainsEveryDirectionForAWhile) {
  Monitored r;
  for (int i = 0; i < 3; ++i) r.Step(false);
  const int64_t end = r.t;
  for (int i = 0; i < DegeneracyMonitor::kCloseAfterWindows; ++i) r.Step(true);
  ASSERT_EQ(r.sink->lines.size(), 2u);
  EXPECT_NE(r.sink->lines[1].find("constrains every direction again after 0.36 s"), std::string::npos) << r.sink->lines[1];
  r.Step(false);  // a second span
  ASSERT_EQ(r.timing.degenerate_spans.size(), 2u);
  EXPECT_EQ(r.timing.degenerate_spans[0].end_ns, end);
  EXPECT_EQ(r.sink->lines.size(), 3u);
  EXPECT_EQ(r.timing.degenerate_windows, 4);
}

TEST(DegeneracyMonitor, WindowsWithTooFewPointsAreNotJudged) {
  const auto sink = std::make_shared<Lines>();
  DegeneracyMonitor monitor(0.02, 1000, Logger(sink, LogLevel::kDebug));  // the window has 300
  Timing timing;
  monitor.Update(Window(false), 0, SecToNs(0.12), 0, &timing);
  EXPECT_EQ(timing.degenerate_windows, 0);
  EXPECT_FALSE(monitor.Axis().has_value());
  EXPECT_TRUE(sink->lines.empty());
}

}  // namespace
}  // namespace clic::estimator
