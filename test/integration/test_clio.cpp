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
