#pragma once
/// The online calibration of the time offsets (estimator.opt_time_offset, paper Sec. V-C2) apart
/// from the states t_I and t_C themselves: when they are states (from a delay after the first
/// motion, past a span held for a second run), whether they have settled, and the camera's coarse
/// alignment by rotation (visual::AlignCameraTime) on the rays tracked between images.
#include <cstdint>
#include <deque>
#include <functional>
#include <limits>
#include <optional>
#include <vector>

#include <Eigen/Geometry>

#include "clic/common/log.h"
#include "clic/common/time.h"
#include "clic/estimator/timing.h"
#include "clic/visual/time_alignment.h"

namespace clic::estimator {

class TimeOffsetCalibrator {
 public:
  struct Options {
    bool enabled = false;     ///< estimator.opt_time_offset
    bool has_camera = false;
    double delay_s = 1.0;     ///< estimator.time_offset_delay_s
    double search_s = 0.05;   ///< camera.time_offset_search_s
    int64_t window_ns = 0;
  };
  TimeOffsetCalibrator(const Options& options, Logger logger);

  /// The rays of the last this many seconds enter the camera's alignment.
  static constexpr double kRayPairSpanS = 4.0;

  /// The motion starts (the first moving window's start; a seeded start: at once).
  void MotionStarted(int64_t t_ns) { first_motion_ns_ = t_ns; }
  /// The offsets are what the data up to t_ns settled on: held over it, and t_C not aligned again.
  void HoldUntil(int64_t t_ns) {
    hold_until_ns_ = t_ns;
    camera_aligned_ = true;
  }
  /// Whether t_I (and t_C) are states in the window starting at window_start_ns.
  bool Estimates(int64_t window_start_ns) const {
    return o_.enabled && first_motion_ns_ && window_start_ns - *first_motion_ns_ >= SecToNs(o_.delay_s) &&
           window_start_ns >= hold_until_ns_;
  }
  /// After a solved window: the offsets it ends with into timing.time_offsets, and into the last
  /// second's estimates that tell whether they have settled.
  void Record(int64_t index, int64_t begin_ns, int64_t end_ns, int64_t t0_ns, bool estimated, double t_i, double t_c,
              Timing* timing);
  /// t_I was estimated over the last second and moved by less than 0.5 ms in it.
  bool ImuSettled() const;
  /// t_I has settled and t_C (with a camera) has been aligned by rotation and follows t_I or, since
  /// it stopped, moved by less than that too.
  bool Settled() const;
  bool CameraAligned() const { return camera_aligned_; }
  /// The alignment found t_C relative to t_I, which has not settled yet: t_C follows t_I.
  bool CameraFollowsImu() const { return camera_minus_imu_.has_value(); }

  /// Until the camera is aligned: the rays of a frame's features matched to the previous frame's.
  void AddFrame(int64_t t_ns, const std::vector<uint64_t>& ids, const std::vector<Eigen::Vector3d>& bearings);
  /// What AlignCamera did to t_C.
  enum class CameraStep { kNone, kFollowed, kAligned };
  /// Before a window's solve: t_C follows t_I while it should, or the alignment by rotation is
  /// tried (once a second at most, over the rays of the kRayPairSpanS before the window's end).
  /// image_time: a stamp on the LiDAR clock at the current t_C; gyro: the IMU's rotation between
  /// two LiDAR-clock times.
  CameraStep AlignCamera(int64_t index, int64_t begin_ns, int64_t end_ns, double t_i, double* t_c,
                         const std::function<int64_t(int64_t)>& image_time,
                         const std::function<std::optional<Eigen::Quaterniond>(int64_t, int64_t)>& gyro,
                         const Eigen::Quaterniond& q_ic);

 private:
  struct Rays {
    int64_t t_ns = 0;
    std::vector<uint64_t> ids;
    std::vector<Eigen::Vector3d> bearings;
  };
  size_t WindowsPerSecond() const;

  Options o_;
  Logger log_;
  std::optional<int64_t> first_motion_ns_;
  int64_t hold_until_ns_ = std::numeric_limits<int64_t>::min();
  bool camera_aligned_ = false;
  std::optional<double> camera_minus_imu_;   ///< t_C - t_I found by the alignment while t_C follows t_I
  std::deque<double> recent_imu_offsets_;    ///< t_I after each of the last second's windows that estimated it
  std::deque<double> recent_camera_offsets_;  ///< t_C likewise, since it stopped following t_I
  int64_t align_tried_ns_ = std::numeric_limits<int64_t>::min();
  std::deque<visual::RayPair> ray_pairs_;
  std::optional<Rays> ray_prev_;
};

}  // namespace clic::estimator
