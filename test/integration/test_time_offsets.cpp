// Online temporal calibration (paper Sec. V-C2): on a short simulated hand-held sequence whose IMU
// and camera clocks are offset from the LiDAR's by known amounts, CLIC recovers both offsets.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "clic/common/config.h"
#include "clic/estimator/estimator.h"
#include "clic/estimator/options_io.h"
#include "clic/sim/simulator.h"
#include "support/sim_feeder.h"

namespace clic {
namespace {

struct Result {
  estimator::Timing timing;
  double ape = 0.0;
};

/// Simulates the Newer College layout (campus, hand-held, camera) with the IMU's stamps
/// imu_offset and the camera's camera_offset off the true time, and runs CLIC on it.
Result RunClic(double duration_s, double imu_offset, double camera_offset, const std::vector<std::string>& overrides) {
  sim::SimulatorOptions o;
  o.layout = "ncd";
  o.scene = sim::ScenePreset::kCampus;
  o.motion.kind = sim::MotionKind::kHandheld;
  o.motion.duration_s = duration_s;
  o.seed = 2;
  o.imu_time_offset = imu_offset;
  o.camera_time_offset = camera_offset;
  sim::Simulator sim;
  std::string error;
  EXPECT_TRUE(sim.Init(o, &error)) << error;
  Config cfg = Config::FromFile(std::string(CLIC_SOURCE_DIR) + "/config/ncd/clic.yaml");
  cfg.ApplyOverrides(overrides);
  estimator::Estimator est(estimator::LoadEstimatorOptions(cfg), Logger(nullptr, LogLevel::kWarn));
  test::Feeder feeder(&est, o.start_stamp_ns);
  feeder.images = true;
  sim.Run(&feeder);
  for (const auto& p : est.TakeRemainingPoses()) feeder.poses.push_back(p);
  Result r;
  r.timing = est.Timings();
  r.ape = test::Ape(feeder.poses, sim.GroundTruth(), o.start_stamp_ns);
  return r;
}

TEST(TimeOffsetCalibration, RecoversKnownImuAndCameraOffsets) {
  // Stamps = true time + offset, so the offsets to find are their negatives: t_I = +15 ms (an IMU
  // sample stamped t was measured at t + t_I), t_C = -12 ms.
  const double imu_offset = -0.015, camera_offset = 0.012;
  const Result r = RunClic(14.0, imu_offset, camera_offset, {"estimator.opt_time_offset=true"});
  ASSERT_FALSE(r.timing.time_offsets.empty());
  const auto& first = r.timing.time_offsets.front();
  EXPECT_FALSE(first.estimated);  // held at the start values for time_offset_delay_s
  EXPECT_EQ(first.imu, 0.0);
  const auto& last = r.timing.time_offsets.back();
  ASSERT_TRUE(last.estimated);
  std::printf("t_I %.3f ms (truth %.1f), t_C %.3f ms (truth %.1f), APE %.4f m\n", last.imu * 1e3, -imu_offset * 1e3,
              last.camera * 1e3, -camera_offset * 1e3, r.ape);
  // Measured: t_I 15.061 ms, t_C -11.821 ms after 9 s of estimation (errors 0.06 and 0.18 ms),
  // APE 0.015 m; the bounds allow 1 ms. (scripts/bench_time_offsets runs the sweep of the paper's
  // Fig. 11 over 60 s.)
  EXPECT_NEAR(last.imu, -imu_offset, 1e-3);
  EXPECT_NEAR(last.camera, -camera_offset, 1e-3);
  EXPECT_LT(r.ape, 0.05);
}

}  // namespace
}  // namespace clic
