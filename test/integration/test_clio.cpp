// The LiDAR-inertial estimator on short simulated sequences, in memory (simulator -> core):
// the APE stays within bounds measured on these very sequences.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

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

/// A LiDAR-degenerate open field (ground only) from a standing start: horizontally only the IMU
/// says where the sensor is, so an unheld still period drifts. Returns the estimator's timing and
/// fills the largest speed error while standing (after the initialization) and the speed error
/// 0.5 s after the motion starts.
estimator::Timing StillStart(double motion_sigmas, double* still_speed, double* onset_error) {
  sim::SimulatorOptions o;
  o.layout = "lvi";
  o.scene = sim::ScenePreset::kOpenField;
  o.motion.kind = sim::MotionKind::kHandheld;
  o.motion.duration_s = 4.0;
  o.camera = false;
  o.seed = 4;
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

// Measured (seed 4): held, at most 0.0038 m/s while standing and 0.0085 m/s off 0.5 s into the
// motion; not held, up to 0.19 m/s while standing (steps at the window joints) and 0.017 m/s off.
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
