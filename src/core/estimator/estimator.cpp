// Estimator: the IMU and LiDAR input's checks, window scheduling, the output.
// The per-window problem (initialization of new knots, association, solve, marginalization) is in
// window.cpp.
#include "clic/estimator/estimator.h"
#include "clic/factor/imu_factor.h"

#include <algorithm>
#include <chrono>
#include <stdexcept>

#include "window.h"
#include "clic/lidar/deskew.h"
#include "clic/lidar/feature_extractor.h"

namespace clic::estimator {
namespace {

std::vector<Eigen::Isometry3d> LidarExtrinsics(const EstimatorOptions& options) {
  std::vector<Eigen::Isometry3d> T_imu_lidar;
  for (const LidarSensorOptions& l : options.lidars) T_imu_lidar.push_back(l.T_imu_lidar);
  return T_imu_lidar;
}

}  // namespace

Estimator::Estimator(const EstimatorOptions& options, Logger logger)
    : o_(options),
      log_(std::move(logger)),
      initializer_(options.init, log_),
      imu_noise_(factor::ImuNoise::FromDensities(options.imu.gyro_noise, options.imu.accel_noise, options.imu.rate_hz),
                 options.imu.adaptive_noise, options.imu.adaptive_noise_memory_s, options.imu.max_noise_scale),
      grid_{0, SecToNs(options.knot_dt), SecToNs(options.knot_dt) * options.eta},
      imu_(options.imu, options.health.max_imu_gap_s, log_),
      lidar_(options.lidars.size()),
      mapper_(options.map, LidarExtrinsics(options)),
      output_(options.output_rate_hz),
      health_(options.health, options.lidars.size(), grid_.window_ns, log_),
      degeneracy_(options.health.degenerate_ratio, options.health.min_points, log_),
      offsets_({options.opt_time_offset, options.camera.has_value(), options.time_offset_delay_s,
                options.camera ? options.camera->time_offset_search_s : 0.0, grid_.window_ns},
               log_),
      loops_(options.loop) {
  imu_time_offset_ = o_.imu.time_offset;
  for (const LidarSensorOptions& l : o_.lidars) {
    extrinsics_.push_back({Eigen::Quaterniond(l.T_imu_lidar.linear()), l.T_imu_lidar.translation()});
  }
  if (o_.camera) {
    std::string error;
    camera_ = visual::MakeCameraModel(o_.camera->Params(), &error);
    if (!camera_) throw std::invalid_argument("camera: " + error);
    front_end_ = std::make_unique<ImageFrontEnd>(o_.camera->tracker, camera_);
    cam_.q_ic = Eigen::Quaterniond(o_.camera->T_imu_cam.linear()).normalized();
    cam_.t_ic = o_.camera->T_imu_cam.translation();
    cam_.time_offset = o_.camera->time_offset;
    visual_ = std::make_unique<VisualBackEnd>(*o_.camera, camera_, o_.opt_time_offset, trajectory_, cam_, mapper_,
                                              timing_, log_);
  }
}

Estimator::~Estimator() = default;

std::unique_ptr<visual::FeatureTracker> Estimator::ReleaseTracker() {
  FinishTracking();
  return front_end_->Release();
}

void Estimator::RecordTrackedFrames(bool on) {
  if (front_end_) front_end_->Record(on);
}

std::vector<visual::TrackedFrame> Estimator::TakeTrackedFrames() {
  return front_end_ ? front_end_->TakeRecorded() : std::vector<visual::TrackedFrame>{};
}

const visual::TrackedFrame& Estimator::LastTrackedFrame() const {
  static const visual::TrackedFrame kNone;
  return front_end_ ? front_end_->LastTracked() : kNone;
}

const lidar::LocalMap& Estimator::Map() const { return mapper_.Map(); }

Eigen::Vector3d Estimator::Gravity() const {
  return factor::TiltedGravity(Eigen::Vector3d(0.0, 0.0, -o_.imu.gravity), gravity_tilt_.data());
}

Eigen::Vector3d Estimator::GyroBias() const { return biases_.Empty() ? Eigen::Vector3d::Zero() : biases_.Newest().gyro; }
Eigen::Vector3d Estimator::AccelBias() const {
  return biases_.Empty() ? Eigen::Vector3d::Zero() : biases_.Newest().accel;
}

void Estimator::AddImu(const ImuSample& s) {
  if (!imu_.Add(s, &timing_)) return;
  if (camera_) {
    // A second for the tracker's prediction; with the camera's time offset to align, the span its
    // rays are collected over and the offsets searched.
    const double keep_s = o_.opt_time_offset && !offsets_.CameraAligned() ? TimeOffsetCalibrator::kRayPairSpanS + 3.0 : 1.0;
    front_end_->AddImu(s, keep_s);
  }
  if (init_ && next_window_ == 0 && !have_extero_ && s.t_ns - grid_.t0_ns > SecToNs(5.0)) {
    // Initialized, but no LiDAR scan or image has come to start the first window with: start the
    // initialization again later (bounded memory; the sensor may have moved meanwhile).
    log_.LogOnce(LogLevel::kWarn, "no-extero", "no usable LiDAR scan or image within 5 s of the IMU initialization: "
                 "no window is solved without one; the initialization starts again (reported once)");
    init_.reset();
    trajectory_.reset();
    biases_.Clear();
  }
  if (init_) return;
  init_ = initializer_.Add(s);
  if (!init_) {
    // Until the initialization succeeds keep only the recent past (bounded memory).
    const int64_t keep_from = s.t_ns - SecToNs(std::max(2.0, 2.0 * o_.init.window_s));
    while (!imu_.Samples().empty() && imu_.Samples().front().t_ns < keep_from) imu_.Samples().pop_front();
    lidar_.DropBefore(keep_from);
    mapper_.DropBefore(keep_from - SecToNs(1.0));
    if (front_end_) {
      std::deque<Frame>& frames = front_end_->Waiting();
      while (!frames.empty() && ImageTime(frames.front().t_ns) < keep_from) frames.pop_front();
    }
    return;
  }
  StartAt(*init_);
}

std::string Estimator::StartupStatus() const {
  if (next_window_ > 0) return {};
  if (!Initialized()) return "the IMU initialization did not complete: " + initializer_.Status();
  return have_extero_ ? "the IMU initialized but no window was complete before the data ended"
                      : "the IMU initialized but no usable LiDAR scan or image followed it";
}

void Estimator::StartAt(const InitialState& init) {
  init_ = init;
  grid_.t0_ns = init.t_ns;
  trajectory_.emplace(grid_.dt_ns, grid_.t0_ns);
  biases_.Start({init.gyro_bias, init.accel_bias});
  gravity_tilt_ = init.gravity_tilt;
  still_ = !init.seeded;
  // Without a stillness test (init.motion_sigmas 0) the motion is taken to start at once.
  if (init.seeded || !(o_.init.motion_sigmas > 0.0)) offsets_.MotionStarted(grid_.t0_ns);
  output_.Start(grid_.t0_ns);
  health_.Start(grid_.t0_ns);
  while (!imu_.Samples().empty() && imu_.Samples().front().t_ns < grid_.t0_ns) imu_.Samples().pop_front();
}

void Estimator::Seed(const InitialState& state) {
  if (init_ || !imu_.Samples().empty()) throw std::logic_error("Estimator::Seed: call it before any measurement");
  InitialState s = state;
  s.seeded = true;
  StartAt(s);
}

void Estimator::AddScan(const LidarScan& scan) {
  const auto t_start = std::chrono::steady_clock::now();
  lidar::PlanarScan planar = lidar::ExtractPlanarScan(scan, o_.features);
  timing_.stage_s["others"] += std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  AddPlanarScan(std::move(planar));
}

void Estimator::AddPlanarScan(lidar::PlanarScan scan) {
  const auto t_start = std::chrono::steady_clock::now();
  if (scan.lidar < 0 || scan.lidar >= static_cast<int>(o_.lidars.size())) {
    log_.LogOnce(LogLevel::kError, "scan-unknown-lidar", "a scan of LiDAR " + std::to_string(scan.lidar) + " but only " +
                 std::to_string(o_.lidars.size()) + " are configured: such scans are dropped (reported once)");
    return;
  }
  if (!imu_.Samples().empty() && std::abs(scan.end_ns - ImuTime(imu_.Samples().back().t_ns)) > SecToNs(o_.health.max_clock_skew_s)) {
    ++timing_.clock_skew_drops;
    log_.LogOnce(LogLevel::kError, "lidar-clock-" + std::to_string(scan.lidar),
                 "LiDAR " + std::to_string(scan.lidar) + ": a scan ending at " + std::to_string(NsToSec(scan.end_ns)) +
                 " s arrived when the newest IMU sample was at " + std::to_string(NsToSec(imu_.Samples().back().t_ns)) +
                 " s: its clock is " + std::to_string(NsToSec(scan.end_ns - ImuTime(imu_.Samples().back().t_ns))) +
                 " s off the IMU's (beyond health.max_clock_skew_s): such scans are dropped (check the driver's time "
                 "source; reported once)");
    return;
  }
  if (!lidar_.Accept(scan.lidar, scan.end_ns)) {
    log_.LogOnce(LogLevel::kWarn, "scan-order-" + std::to_string(scan.lidar),
                 "LiDAR " + std::to_string(scan.lidar) + ": a scan not newer than the previous one was dropped");
    return;
  }
  have_extero_ = true;
  std::vector<LidarPoint> planar = std::move(scan.points);
  if (init_ && init_->seeded && scan.start_ns < grid_.t0_ns) {
    // A re-initialization in motion knows nothing of the time before its start (a static one
    // holds the pose there): those points would be deskewed as if standing still.
    planar.erase(std::remove_if(planar.begin(), planar.end(), [&](const LidarPoint& p) { return p.t_ns < grid_.t0_ns; }),
                 planar.end());
  }
  lidar_.Add(scan.lidar, planar);
  mapper_.Add(scan.lidar, scan.end_ns, std::move(planar));
  timing_.stage_s["others"] += std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
}

bool Estimator::Ready(int64_t w) const {
  if (!trajectory_ || imu_.Samples().empty()) return false;
  const int64_t end = WindowStart(w + 1);
  if (ImuTime(imu_.Samples().back().t_ns) < end) return false;
  // Every LiDAR must have delivered its points up to the window's end -- unless the IMU is
  // lidar_wait_s ahead: a silent LiDAR must not stall the estimator (its window goes without it).
  // Not before any scan or image came: the first window needs one.
  const bool waited = have_extero_ && ImuTime(imu_.Samples().back().t_ns) >= end + SecToNs(o_.lidar_wait_s);
  for (int64_t e : lidar_.LastEnds()) {
    if (e < end && !waited) return false;
  }
  // The camera too: the frames exposed before the end should be in (again unless it is silent).
  if (camera_ && !waited &&
      (front_end_->NewestStamp() == std::numeric_limits<int64_t>::min() ||
       ImageTime(front_end_->NewestStamp()) < end + SecToNs(o_.camera->lookahead_s))) {
    return false;
  }
  return true;
}

int Estimator::Process() {
  int solved = 0;
  AwaitFrames(std::numeric_limits<int64_t>::min());  // what the front-end thread has done so far
  while (!health_.Diverged() && Ready(next_window_)) {
    AwaitFrames(WindowStart(next_window_ + 1));
    Solve(next_window_++);
    ++solved;
    if (o_.loop.enable) UpdateLoop(WindowStart(next_window_));
  }
  return solved;
}

void Estimator::UpdateMap(int64_t final_ns) {
  // Not while the association is failing (health.min_association_ratio): a scan that does not
  // match the map would enter it where the estimate is wrong and hide the failure.
  ScanMapper::KeyscanCallback to_loops;
  if (o_.loop.enable) {
    to_loops = [this](int64_t t_ns, const Eigen::Isometry3d& T_w_i, const std::vector<Eigen::Vector3d>& points_w) {
      loops_.AddKeyscan(t_ns, T_w_i, points_w);
    };
  }
  mapper_.Update(final_ns, *trajectory_, grid_.t0_ns, health_.AssociationOk(), to_loops);
  timing_.dynamic_held_back = mapper_.HeldBack();
  timing_.dynamic_removed = mapper_.Removed();
}

std::optional<Estimator::State> Estimator::LatestState() const {
  if (!trajectory_ || next_window_ == 0) return std::nullopt;
  State s;
  s.t_ns = WindowStart(next_window_);
  const auto pose = trajectory_->PoseAt(s.t_ns);
  if (!pose) return std::nullopt;
  s.q_w_i = pose->q_w_b;
  s.p_w_i = pose->p_w_b;
  s.v_w = *trajectory_->Velocity(s.t_ns);
  s.gyro_bias = GyroBias();
  s.accel_bias = AccelBias();
  s.gravity_tilt = gravity_tilt_;
  return s;
}

std::vector<spline::TimedPose> Estimator::TakeFinalPoses() {
  std::vector<spline::TimedPose> out;
  if (trajectory_) output_.EmitFinal(*trajectory_, &out);
  return out;
}

std::vector<spline::TimedPose> Estimator::TakeRemainingPoses() {
  std::vector<spline::TimedPose> out;
  if (health_.Diverged()) return TakeFinalPoses();  // nothing of the diverged window
  if (trajectory_ && next_window_ > 0) output_.Emit(*trajectory_, WindowStart(next_window_) + 1, &out);
  return out;
}

}  // namespace clic::estimator
