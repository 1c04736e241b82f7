#pragma once
/// Coarse camera time offset from the gyro: the gyro's rotation between two consecutive images,
/// taken at their stamps + t_C, turns the previous image's rays into the current frame; with the
/// right t_C what is left is the parallax of the translation, which one translation direction per
/// image pair explains (the epipolar constraint with the rotation known). A wrong t_C leaves the
/// rotation of the mistimed interval, |w| |dt_C| per image pair, which it does not. The search
/// takes the t_C on a grid that minimizes the robust mean epipolar residual, refined by a parabola.
///
/// It starts the online calibration when t_C is far off: with 20 ms wrong and a hand-held camera
/// turning at 3 rad/s the camera poses on the spline are 60 mrad (tens of pixels) wrong, few
/// landmarks triangulate, and the smoother has little to estimate t_C with.
#include <Eigen/Geometry>

#include <functional>
#include <optional>
#include <vector>

namespace clic::visual {

/// The rays of the features tracked between two consecutive images (camera frame, unit).
struct RayPair {
  int64_t prev_ns = 0, cur_ns = 0;  ///< the images' stamps (camera clock)
  std::vector<Eigen::Vector3d> prev, cur;
};

struct TimeAlignmentOptions {
  double range_s = 0.05;      ///< search t0 - range .. t0 + range
  double step_s = 0.001;      ///< grid step
  double max_angle = 0.02;    ///< a ray's epipolar residual (a sine) is truncated here (outliers)
  int min_pairs = 20;         ///< image pairs needed
  /// The minimum must be clear: its cost at most this fraction of the mean cost at the range's ends
  /// (a camera that barely turns leaves the cost flat: no answer).
  double max_cost_ratio = 0.6;
};

struct TimeAlignment {
  bool ok = false;
  double t_c = 0.0;             ///< the offset found (s), when ok
  double cost_min = 0.0;        ///< mean squared truncated residual at the minimum
  double cost_ends = 0.0;       ///< ... and at the ends of the range (mean of both)
  int pairs = 0;                ///< image pairs used
};

/// gyro_rotation(from, to): the IMU's rotation R_from_to over [from, to] (LiDAR clock, ns), or
/// nothing when the IMU does not cover it; R_i_c: camera-to-IMU rotation; t0: the offset to search
/// around (s).
TimeAlignment AlignCameraTime(const std::vector<RayPair>& pairs,
                              const std::function<std::optional<Eigen::Quaterniond>(int64_t, int64_t)>& gyro_rotation,
                              const Eigen::Quaterniond& R_i_c, double t0, const TimeAlignmentOptions& options);

}  // namespace clic::visual
