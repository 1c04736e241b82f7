#include "clic/estimator/time_offset_calibrator.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

namespace clic::estimator {
namespace {

/// A full second of estimates (one per window) that moved by less than 0.5 ms over it.
bool MovedLittle(const std::deque<double>& recent, size_t windows_per_second) {
  if (recent.size() < windows_per_second) return false;
  const auto [lo, hi] = std::minmax_element(recent.begin(), recent.end());
  return *hi - *lo < 5e-4;
}

}  // namespace

TimeOffsetCalibrator::TimeOffsetCalibrator(const Options& options, Logger logger) : o_(options), log_(std::move(logger)) {}

size_t TimeOffsetCalibrator::WindowsPerSecond() const {
  return static_cast<size_t>(std::ceil(1.0 / NsToSec(o_.window_ns)));
}

void TimeOffsetCalibrator::Record(int64_t index, int64_t begin_ns, int64_t end_ns, int64_t t0_ns, bool estimated,
                                  double t_i, double t_c, Timing* timing) {
  if (estimated && (timing->time_offsets.empty() || !timing->time_offsets.back().estimated)) {
    log_.Info("time offsets are estimated from window ", index, " on (", NsToSec(begin_ns - t0_ns), " s after the start)");
  }
  timing->time_offsets.push_back({end_ns, t_i, t_c, estimated});
  // The last second of t_I estimates (ImuSettled).
  if (estimated) recent_imu_offsets_.push_back(t_i);
  while (recent_imu_offsets_.size() > WindowsPerSecond()) recent_imu_offsets_.pop_front();
  if (estimated && o_.has_camera && camera_aligned_ && !camera_minus_imu_) {
    recent_camera_offsets_.push_back(t_c);
    while (recent_camera_offsets_.size() > WindowsPerSecond()) recent_camera_offsets_.pop_front();
  }
}

bool TimeOffsetCalibrator::ImuSettled() const { return MovedLittle(recent_imu_offsets_, WindowsPerSecond()); }

bool TimeOffsetCalibrator::Settled() const {
  if (!o_.enabled || !ImuSettled()) return false;
  // t_C, once aligned by rotation, follows t_I until that has settled: it is as settled as t_I
  // then (what the smoother makes of it on its own is left to a run with these offsets).
  return !o_.has_camera || (camera_aligned_ && (camera_minus_imu_ || MovedLittle(recent_camera_offsets_, WindowsPerSecond())));
}

void TimeOffsetCalibrator::AddFrame(int64_t t_ns, const std::vector<uint64_t>& ids,
                                    const std::vector<Eigen::Vector3d>& bearings) {
  if (ray_prev_) {
    visual::RayPair p;
    p.prev_ns = ray_prev_->t_ns;
    p.cur_ns = t_ns;
    std::unordered_map<uint64_t, size_t> prev;
    for (size_t i = 0; i < ray_prev_->ids.size(); ++i) prev[ray_prev_->ids[i]] = i;
    for (size_t i = 0; i < ids.size() && p.cur.size() < 80; ++i) {
      const auto it = prev.find(ids[i]);
      if (it == prev.end()) continue;
      p.prev.push_back(ray_prev_->bearings[it->second]);
      p.cur.push_back(bearings[i]);
    }
    if (!p.cur.empty()) ray_pairs_.push_back(std::move(p));
    // Bounded by the newest frame; the alignment takes those of the span before its window's end
    // (the frames taken ahead of the window depend on the front end thread's progress).
    while (!ray_pairs_.empty() && ray_pairs_.front().cur_ns < t_ns - SecToNs(kRayPairSpanS + 2.0)) ray_pairs_.pop_front();
  }
  ray_prev_ = Rays{t_ns, ids, bearings};
}

TimeOffsetCalibrator::CameraStep TimeOffsetCalibrator::AlignCamera(
    int64_t index, int64_t begin_ns, int64_t end_ns, double t_i, double* t_c,
    const std::function<int64_t(int64_t)>& image_time,
    const std::function<std::optional<Eigen::Quaterniond>(int64_t, int64_t)>& gyro, const Eigen::Quaterniond& q_ic) {
  if (camera_minus_imu_) {
    // The alignment found t_C relative to the IMU's clock: t_C follows t_I until that has settled.
    if (ImuSettled()) {
      log_.Info("camera time offset: t_I has settled (", t_i * 1e3, " ms); t_C (", *t_c * 1e3,
                " ms) is estimated from window ", index, " on");
      camera_minus_imu_.reset();
      return CameraStep::kNone;
    }
    *t_c = t_i + *camera_minus_imu_;
    return CameraStep::kFollowed;
  }
  if (camera_aligned_ || !Estimates(begin_ns)) return CameraStep::kNone;
  if (align_tried_ns_ > begin_ns - SecToNs(1.0)) return CameraStep::kNone;  // once a second at most
  align_tried_ns_ = begin_ns;
  std::vector<visual::RayPair> pairs;
  for (const visual::RayPair& p : ray_pairs_) {
    const int64_t t = image_time(p.cur_ns);
    if (t < end_ns && t >= end_ns - SecToNs(kRayPairSpanS)) pairs.push_back(p);
  }
  visual::TimeAlignmentOptions options;
  options.range_s = o_.search_s;
  const visual::TimeAlignment a = AlignCameraTime(pairs, gyro, q_ic, *t_c, options);
  if (!a.ok) {
    log_.Info("camera time offset: no clear alignment by rotation over ", a.pairs, " image pairs (cost ", a.cost_min,
              " vs ", a.cost_ends, " at +-", options.range_s * 1e3, " ms); tried again in a second");
    return CameraStep::kNone;
  }
  // What the rotations measure is the camera's offset against the gyro's clock: t_C - t_I.
  log_.Info("camera time offset aligned by rotation over ", a.pairs, " image pairs: t_C - t_I = ", (a.t_c - t_i) * 1e3,
            " ms (was ", (*t_c - t_i) * 1e3, "; cost ", a.cost_min, " vs ", a.cost_ends, " at +-", options.range_s * 1e3,
            " ms), so t_C ", *t_c * 1e3, " -> ", a.t_c * 1e3, " ms at t_I = ", t_i * 1e3, " ms",
            ImuSettled() ? "" : " (t_C follows t_I until that has settled)");
  *t_c = a.t_c;
  camera_aligned_ = true;
  // The rotations were the gyro's at the current t_I: what was found is t_C - t_I.
  if (!ImuSettled()) camera_minus_imu_ = a.t_c - t_i;
  ray_pairs_.clear();
  ray_prev_.reset();
  return CameraStep::kAligned;
}

}  // namespace clic::estimator
