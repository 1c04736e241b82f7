#pragma once
/// Follows the windows whose LiDAR residuals leave a translation direction unconstrained (a
/// tunnel's or a corridor's axis, an open field's ground plane; lidar::PlaneInformation): logs the
/// start and the end of each such span once, and counts the windows and the spans in Timing. A
/// span ends once the LiDAR has constrained every direction for kCloseAfterWindows windows in a
/// row: a pillar passing through the beams does not split a corridor into spans.
#include <cstdint>
#include <optional>

#include "clic/common/log.h"
#include "clic/estimator/timing.h"
#include "clic/lidar/degeneracy.h"

namespace clic::estimator {

class DegeneracyMonitor {
 public:
  static constexpr int kCloseAfterWindows = 8;  ///< about 1 s at the default 0.12 s windows

  /// min_ratio: a window is degenerate when its weakest translation direction carries less than
  /// this share of the strongest one's information (0: never); windows of fewer than min_points
  /// associated points are not judged (a silent or lost LiDAR is the health monitor's).
  DegeneracyMonitor(double min_ratio, int min_points, Logger log)
      : min_ratio_(min_ratio), min_points_(min_points), log_(std::move(log)) {}

  /// After a window's association; t0_ns: the run's start, for the log's times.
  void Update(const lidar::Localizability& l, int64_t begin_ns, int64_t end_ns, int64_t t0_ns, Timing* timing);
  /// The last judged window was degenerate along this direction (world frame, unit).
  std::optional<Eigen::Vector3d> Axis() const {
    return degenerate_ ? std::optional<Eigen::Vector3d>(axis_) : std::nullopt;
  }
  /// A span is under way (it ends after 8 windows that constrain every direction).
  bool InSpan() const { return open_; }

 private:
  double min_ratio_;
  int min_points_;
  Logger log_;
  bool open_ = false;  ///< a span is under way (the last of Timing::degenerate_spans)
  Eigen::Vector3d axis_ = Eigen::Vector3d::UnitX();  ///< the last degenerate window's direction
  bool degenerate_ = false;  ///< the last judged window had a direction below min_ratio
  int constrained_in_a_row_ = 0;  ///< windows since the last degenerate one (while open_)
};

}  // namespace clic::estimator
