// Estimator: the camera's input (paper Sec. V-B) -- checks and tracking on arrival (ImageFrontEnd),
// the gyro's prediction, t_C's alignment; the keyframe window and its factors are VisualBackEnd's.
#include <ceres/ceres.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <set>
#include <unordered_map>

#include "clic/common/imu_integration.h"
#include "clic/factor/visual_factor.h"
#include "clic/visual/image_codec.h"
#include "clic/visual/triangulation.h"
#include "window.h"

namespace clic::estimator {
namespace {

using Clock = std::chrono::steady_clock;

}  // namespace

int64_t Estimator::ImageTime(int64_t stamp_ns) const { return cam_.ImageTime(stamp_ns); }



std::optional<Eigen::Quaterniond> Estimator::GyroRotation(int64_t from_ns, int64_t to_ns) const {
  // The static period's bias, not the latest estimate: the prediction (and so the tracks) must not
  // depend on how many windows are solved when an image arrives (camera.lookahead_s, threads).
  // Over one image interval the difference is far below a pixel. from/to are on the LiDAR clock.
  const Eigen::Vector3d bg = init_ ? init_->gyro_bias : Eigen::Vector3d::Zero();  // zero: the time alignment's search
  return IntegrateGyro(front_end_->RecentImu(), from_ns, to_ns, bg, SecToNs(imu_time_offset_));
}

bool Estimator::NewerImage(int64_t t_ns) {
  if (t_ns > front_end_->NewestStamp()) return true;
  log_.LogOnce(LogLevel::kWarn, "image-order", "an image not newer than the previous one was dropped");
  front_end_->CountDropped();
  return false;
}

void Estimator::DropImage(const std::string& key, const std::string& error) {
  log_.LogOnce(LogLevel::kError, key, error);
  front_end_->CountDropped();
}

void Estimator::AddImage(const Image& image) {
  if (!camera_) return;
  const auto t_start = Clock::now();
  if (!imu_.Samples().empty() && std::abs(ImageTime(image.t_ns) - ImuTime(imu_.Samples().back().t_ns)) > SecToNs(o_.health.max_clock_skew_s)) {
    ++timing_.clock_skew_drops;
    log_.LogOnce(LogLevel::kError, "camera-clock", "camera: an image stamped " + std::to_string(NsToSec(image.t_ns)) +
                 " s arrived when the newest IMU sample was at " + std::to_string(NsToSec(imu_.Samples().back().t_ns)) +
                 " s: its clock is off the IMU's by more than health.max_clock_skew_s: such images are dropped (check "
                 "the driver's time source; reported once)");
    front_end_->CountDropped();
    return;
  }
  if (!NewerImage(image.t_ns)) return;
  // On the front end's thread a compressed image is decoded and checked there; otherwise here
  // (a raw image is used as it is, not copied).
  const bool deferred = o_.camera->frontend_thread && !image.compressed.empty();
  std::optional<Image> decoded;
  if (!deferred) {
    std::string key = "image-size", error;
    if (!image.compressed.empty()) decoded = image;
    const bool ok = decoded ? front_end_->DecodeAndCheck(&*decoded, &key, &error) : front_end_->SizeFits(image, &error);
    if (!ok) return DropImage(key, error);
  }
  // The gyro predicts the features' motion between the images (the KLT's start, the RANSAC's
  // rotation) through t_C - t_I: while estimator.opt_time_offset has not aligned them yet, the
  // configured ones may be tens of ms off, and a wrong rotation makes the RANSAC refuse good
  // tracks; the tracker then goes without (its tracks, independent of the offsets, serve a second
  // run as they are). Before the IMU initialization the gyro's bias is not known: a zero one would
  // rotate a still image by it (EuRoC V1_01: 0.08 rad/s, 1.8 px per image) and the RANSAC refuse
  // good tracks against that; the tracker goes without until then.
  std::optional<Eigen::Quaterniond> R_prev_cur;
  const int64_t last_ns = front_end_->NewestStamp();
  if (init_ && last_ns != std::numeric_limits<int64_t>::min() && (!o_.opt_time_offset || offsets_.CameraAligned())) {
    const auto R_imu = GyroRotation(ImageTime(last_ns), ImageTime(image.t_ns));
    if (R_imu) R_prev_cur = cam_.q_ic.conjugate() * *R_imu * cam_.q_ic;
  }
  if (o_.camera->frontend_thread) {
    if (front_end_->Queue(decoded ? std::move(*decoded) : image, R_prev_cur)) timing_.frontend_thread = true;
    front_end_->Accepted(image.t_ns);
    return;  // the thread's tracking time is counted when its frames are taken
  }
  AddFrame(front_end_->Track(decoded ? *decoded : image, R_prev_cur));
  timing_.stage_s["visual_frontend"] += SecondsSince(t_start);
}

void Estimator::AwaitFrames(int64_t end_ns) {
  if (!front_end_ || !front_end_->Threaded()) return;
  const double seconds = front_end_->Await([&](int64_t stamp_ns) { return ImageTime(stamp_ns) < end_ns; },
                                           [&](ImageFrontEnd::Result&& r) {
                                             if (r.error.empty()) AddFrame(std::move(r.frame));
                                             else DropImage(r.key, r.error);
                                           });
  timing_.stage_s["visual_frontend"] += seconds;
}

void Estimator::AddTrackedFrame(const visual::TrackedFrame& frame) {
  if (camera_ && NewerImage(frame.t_ns)) AddFrame(frame);
}

void Estimator::AddFrame(visual::TrackedFrame tracked) {
  front_end_->Accepted(tracked.t_ns);  // a queued image may be newer
  have_extero_ = true;
  ++timing_.images;
  const Frame& f = front_end_->Accept(std::move(tracked));
  if (o_.opt_time_offset && !offsets_.CameraAligned()) offsets_.AddFrame(f.t_ns, f.ids, f.bearings);
}

void Estimator::AlignCameraTimeOffset(Window* win) {
  const auto step = offsets_.AlignCamera(
      win->index, win->begin_ns, win->end_ns, imu_time_offset_, &cam_.time_offset,
      [this](int64_t stamp_ns) { return ImageTime(stamp_ns); },
      [this](int64_t from, int64_t to) { return GyroRotation(from, to); }, cam_.q_ic);
  if (step == TimeOffsetCalibrator::CameraStep::kNone) return;
  win->camera_time_offset_start = cam_.time_offset;
  // What the prior knew of t_C was linearized far from there: forgotten.
  if (step == TimeOffsetCalibrator::CameraStep::kAligned && prior_) prior_->Diffuse(&cam_.time_offset, 1.0);
}

















std::vector<Eigen::Vector3d> Estimator::Landmarks() const {
  return visual_ ? visual_->Landmarks() : std::vector<Eigen::Vector3d>{};
}

}  // namespace clic::estimator
