// The LiDAR-inertial estimator on short simulated sequences, in memory (simulator -> core):
// the APE stays within bounds measured on these very sequences.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "clic/common/config.h"
#include "clic/estimator/estimator.h"
#include "clic/estimator/options_io.h"
#include "clic/sim/simulator.h"
#include "support/sim_feeder.h"

namespace clic {
namespace {

double RunSequence(const std::string& config, const std::string& layout, sim::ScenePreset scene, sim::MotionKind motion,
           int lidars) {
  sim::SimulatorOptions o;
  o.layout = layout;
  o.scene = scene;
  o.motion.kind = motion;
  o.motion.duration_s = 15.0;
  o.num_lidars = lidars;
  o.camera = false;
  o.seed = 3;
  sim::Simulator sim;
  std::string error;
  EXPECT_TRUE(sim.Init(o, &error)) << error;
  const Config cfg = Config::FromFile(std::string(CLIC_SOURCE_DIR) + "/config/" + config);
  estimator::Estimator est(estimator::LoadEstimatorOptions(cfg), Logger(nullptr, LogLevel::kWarn));
  test::Feeder feeder(&est, o.start_stamp_ns);
  sim.Run(&feeder);
  for (const auto& p : est.TakeRemainingPoses()) feeder.poses.push_back(p);
  EXPECT_GT(feeder.poses.size(), 1300u);  // 100 Hz over ~14 s after the 0.5 s initialization
  return test::Ape(feeder.poses, sim.GroundTruth(), o.start_stamp_ns);
}

TEST(ClioIntegration, HallDroneWithOneOusterStaysWithinTheMeasuredBound) {
  const double ape = RunSequence("viral/clio.yaml", "viral", sim::ScenePreset::kHall, sim::MotionKind::kDrone, 1);
  RecordProperty("ape_rmse_m", ::testing::PrintToString(ape));
  // Measured: 2.8 mm (seed 3, 15 s); bound about 2x.
  EXPECT_LT(ape, 0.006);
}

TEST(ClioIntegration, CampusVehicleWithAVelodyneStaysWithinTheMeasuredBound) {
  const double ape = RunSequence("lvi/clio.yaml", "lvi", sim::ScenePreset::kCampus, sim::MotionKind::kVehicle, 1);
  RecordProperty("ape_rmse_m", ::testing::PrintToString(ape));
  // Measured: 7.7 mm (seed 3, 15 s); bound about 2x.
  EXPECT_LT(ape, 0.015);
}

}  // namespace
}  // namespace clic

namespace clic {
namespace {

/// The LVI layout's handheld walk on the LiDAR-degenerate open field (ground only), no camera.
sim::SimulatorOptions DegenerateField(double duration_s, uint32_t seed) {
  sim::SimulatorOptions o;
  o.layout = "lvi";
  o.scene = sim::ScenePreset::kOpenField;
  o.motion.kind = sim::MotionKind::kHandheld;
  o.motion.duration_s = duration_s;
  o.camera = false;
  o.seed = seed;
  return o;
}

/// A LiDAR-degenerate open field (ground only) from a standing start: horizontally only the IMU
/// says where the sensor is, so an unheld still period drifts. Returns the estimator's timing and
/// fills the largest speed error while standing (after the initialization) and the speed error
/// 0.5 s after the motion starts.
estimator::Timing StillStart(double motion_sigmas, double* still_speed, double* onset_error) {
  const sim::SimulatorOptions o = DegenerateField(4.0, 4);
  sim::Simulator sim;
  std::string error;
  EXPECT_TRUE(sim.Init(o, &error)) << error;
  Config cfg = Config::FromFile(std::string(CLIC_SOURCE_DIR) + "/config/lvi/clio.yaml");
  cfg.ApplyOverrides({"init.motion_sigmas=" + std::to_string(motion_sigmas)});
  estimator::Estimator est(estimator::LoadEstimatorOptions(cfg), Logger(nullptr, LogLevel::kWarn));
  test::Feeder feeder(&est, o.start_stamp_ns);
  sim.Run(&feeder);
  const spline::CubicTrajectory& traj = *est.Trajectory();
  *still_speed = 0.0;
  for (double t = 0.6; t < o.motion.still_s; t += 0.01) {
    if (const auto v = traj.Velocity(o.start_stamp_ns + SecToNs(t))) *still_speed = std::max(*still_speed, v->norm());
  }
  const double t_onset = o.motion.still_s + 0.5;
  const auto v = traj.Velocity(o.start_stamp_ns + SecToNs(t_onset));
  *onset_error = v ? std::abs(v->norm() - sim.GroundTruth().Velocity(SecToNs(t_onset))->norm()) : 1e9;
  return est.Timings();
}

// Measured (seed 4): held, at most 0.0038 m/s while standing and 0.0082 m/s off 0.5 s into the
// motion; not held, up to 0.17 m/s while standing (steps at the window joints) and 0.014 m/s off
// (0.19 and 0.017 m/s with the gravity held).
// 14 held windows: 12.5 of 0.12 s fit between the 0.5 s initialization and the end of the 2 s
// still period, and the smooth start ramp takes a window or two to exceed 4 standard errors.
TEST(ClioIntegration, AStandingStartIsHeldStillUntilTheFirstMotion) {
  double still_speed = 0.0, onset_error = 0.0;
  const estimator::Timing held = StillStart(4.0, &still_speed, &onset_error);
  std::printf("held: %lld still windows, speed while standing <= %.4f m/s, at the onset %.4f m/s off\n",
              static_cast<long long>(held.still_windows), still_speed, onset_error);
  EXPECT_GE(held.still_windows, 10);
  EXPECT_LE(held.still_windows, 16);
  EXPECT_LT(still_speed, 0.01);
  EXPECT_LT(onset_error, 0.02);
  const estimator::Timing free = StillStart(0.0, &still_speed, &onset_error);
  std::printf("not held: speed while standing <= %.4f m/s, at the onset %.4f m/s off\n", still_speed, onset_error);
  EXPECT_EQ(free.still_windows, 0);
  EXPECT_GT(still_speed, 0.02);  // what holding removes
}

}  // namespace
}  // namespace clic

namespace clic {
namespace {

constexpr double kGravity = 9.81;

/// The hall drone with an accelerometer bias mostly across gravity: the static initialization
/// takes it for a tilt of the world (about |b_across| / g, returned in expected_tilt). Returns the
/// angle between the estimated gravity and the true one, both in the estimator's world frame
/// (rad), and the APE.
double GravityError(double tilt_sigma, double* ape, double* expected_tilt) {
  sim::SimulatorOptions o;
  o.layout = "viral";
  o.scene = sim::ScenePreset::kHall;
  o.motion.kind = sim::MotionKind::kDrone;
  o.motion.duration_s = 15.0;
  o.num_lidars = 1;
  o.camera = false;
  o.seed = 3;
  o.accel_bias = Eigen::Vector3d(0.12, -0.09, 0.03);
  sim::Simulator sim;
  std::string error;
  EXPECT_TRUE(sim.Init(o, &error)) << error;
  Config cfg = Config::FromFile(std::string(CLIC_SOURCE_DIR) + "/config/viral/clio.yaml");
  cfg.ApplyOverrides({"estimator.gravity_tilt_sigma=" + std::to_string(tilt_sigma)});
  estimator::Estimator est(estimator::LoadEstimatorOptions(cfg), Logger(nullptr, LogLevel::kWarn));
  test::Feeder feeder(&est, o.start_stamp_ns);
  sim.Run(&feeder);
  for (const auto& p : est.TakeRemainingPoses()) feeder.poses.push_back(p);
  *ape = test::Ape(feeder.poses, sim.GroundTruth(), o.start_stamp_ns);
  // Standing at the start: the specific force is up in the IMU frame, the bias across it a tilt.
  const Eigen::Vector3d up = sim.GroundTruth().PoseAt(0)->q_w_b.conjugate() * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d b = *o.accel_bias;
  *expected_tilt = (b - b.dot(up) * up).norm() / kGravity;
  // The rotation from the true world to the estimator's, averaged over the final poses.
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  for (const auto& p : feeder.poses) {
    const auto truth = sim.GroundTruth().PoseAt(p.t_ns - o.start_stamp_ns);
    if (truth) sum += p.q_w_b.toRotationMatrix() * truth->q_w_b.toRotationMatrix().transpose();
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(sum, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d R_est_true = svd.matrixU() * svd.matrixV().transpose();
  const Eigen::Vector3d g_true = R_est_true * Eigen::Vector3d(0.0, 0.0, -1.0);
  return std::acos(std::clamp(g_true.dot(est.Gravity().normalized()), -1.0, 1.0));
}

// Measured (seed 3, 15 s): estimated 0.55 mrad off (APE 2.1 mm); held (the paper's fixed
// gravity), 14.1 mrad off (APE 4.2 mm), the tilt the static period could not tell from the bias.
TEST(ClioIntegration, TheGravityTiltThatAnAccelerometerBiasHidesIsEstimated) {
  double ape_estimated = 0.0, ape_held = 0.0, expected = 0.0;
  const double estimated = GravityError(0.02, &ape_estimated, &expected);
  const double held = GravityError(0.0, &ape_held, &expected);
  std::printf("gravity direction error: estimated %.2f mrad (APE %.4f m), held %.2f mrad (APE %.4f m); "
              "the bias across gravity makes %.2f mrad\n", 1e3 * estimated, ape_estimated, 1e3 * held, ape_held,
              1e3 * expected);
  // Held: the initialization's tilt stays (the alignment of the worlds averages the whole run).
  EXPECT_NEAR(held, expected, 0.15 * expected);
  EXPECT_LT(estimated, 0.2 * expected);
  EXPECT_LT(ape_estimated, ape_held);
}

/// Keeps the gyro samples it passes on.
class GyroRecorder : public test::Feeder {
 public:
  using Feeder::Feeder;
  void Imu(const sim::ImuSample& s, int64_t a, int64_t b) override {
    samples.push_back({s.t_ns, s.gyro});
    Feeder::Imu(s, a, b);
  }
  std::vector<std::pair<int64_t, Eigen::Vector3d>> samples;
};

// On the degenerate open field nothing but the gyro sees the yaw rate (the LiDAR has only the
// ground), so the bias about the vertical stays what the static start showed: the mean of its
// 0.5 s, known to std / sqrt(n) (1.4 mrad/s for this IMU). The estimator's prior on the initial
// bias is that standard error; with 0.01 rad/s, the former prior, the bias wandered from the
// static mean, a yaw drift of its own. Measured (seed 2, 10 s; the truth -4.39 mrad/s): moved
// 0.36 standard errors (-4.35 -> -4.85 mrad/s); with the former prior 2.64 (-> -7.97 mrad/s).
TEST(ClioIntegration, TheYawRateBiasOnlyTheStaticStartShowsStaysThere) {
  const sim::SimulatorOptions o = DegenerateField(10.0, 2);
  sim::Simulator sim;
  std::string error;
  ASSERT_TRUE(sim.Init(o, &error)) << error;
  const Config cfg = Config::FromFile(std::string(CLIC_SOURCE_DIR) + "/config/lvi/clio.yaml");
  estimator::Estimator est(estimator::LoadEstimatorOptions(cfg), Logger(nullptr, LogLevel::kWarn));
  GyroRecorder feeder(&est, o.start_stamp_ns);
  sim.Run(&feeder);
  ASSERT_FALSE(feeder.samples.empty());
  double sum = 0.0, sq = 0.0;
  int n = 0;
  for (const auto& [t, w] : feeder.samples) {
    if (t - feeder.samples.front().first > 500000000LL) break;  // the initializer's window
    sum += w.z();
    sq += w.z() * w.z();
    ++n;
  }
  const double mean = sum / n, standard_error = std::sqrt(sq / n - mean * mean) / std::sqrt(n);
  const double moved = est.GyroBias().z() - mean;
  std::printf("yaw-rate bias: static mean %.5f rad/s (standard error %.5f), after 10 s %.5f (truth %.5f): moved "
              "%.2f standard errors\n", mean, standard_error, est.GyroBias().z(), sim.InitialGyroBias().z(),
              moved / standard_error);
  EXPECT_LT(std::abs(moved), 1.0 * standard_error);
}

}  // namespace
}  // namespace clic
