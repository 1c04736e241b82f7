#include "clic/estimator/degeneracy_monitor.h"

#include <algorithm>
#include <cstdio>
#include <string>

#include "clic/common/time.h"

namespace clic::estimator {

namespace {

std::string AxisText(const Eigen::Vector3d& a) {
  // Sign-free: the eigenvector's sign is arbitrary; the largest component made positive.
  Eigen::Index i;
  a.cwiseAbs().maxCoeff(&i);
  const Eigen::Vector3d v = a(i) < 0 ? Eigen::Vector3d(-a) : a;
  char buf[64];
  std::snprintf(buf, sizeof(buf), "(%.2f, %.2f, %.2f)", v.x(), v.y(), v.z());
  return buf;
}

}  // namespace

void DegeneracyMonitor::Update(const lidar::Localizability& l, int64_t begin_ns, int64_t end_ns, int64_t t0_ns,
                               Timing* timing) {
  if (min_ratio_ <= 0.0 || l.points < min_points_) return;
  timing->min_translation_ratio = std::min(timing->min_translation_ratio, l.translation.ratio);
  degenerate_ = lidar::DegenerateTranslations(l, min_ratio_).cols() > 0;
  if (degenerate_) {
    ++timing->degenerate_windows;
    axis_ = l.translation.axis;
    constrained_in_a_row_ = 0;
    if (!open_) {
      open_ = true;
      timing->degenerate_spans.push_back({begin_ns, end_ns, l.translation.axis, l.translation.ratio});
      log_.Warn("the LiDAR is degenerate along ", AxisText(l.translation.axis), " (world frame; the weakest direction has ",
                l.translation.ratio, " of the strongest one's information, ", l.translation.eigenvalue, " of ", l.points,
                " points' worth) from ", NsToSec(begin_ns - t0_ns), " s: along it the IMU and the prior hold the position");
    }
    // The span under way is the last one in the timings (it may last to the end of the run).
    Timing::DegenerateSpan& span = timing->degenerate_spans.back();
    span.end_ns = end_ns;
    span.min_ratio = std::min(span.min_ratio, l.translation.ratio);
  } else if (open_ && ++constrained_in_a_row_ >= kCloseAfterWindows) {
    open_ = false;
    const Timing::DegenerateSpan& span = timing->degenerate_spans.back();
    log_.Info("the LiDAR constrains every direction again after ", NsToSec(span.end_ns - span.begin_ns),
              " s degenerate");
  }
}

}  // namespace clic::estimator
