// The tracker's gyro prediction before the IMU is initialized (issue 23): the bias is not known
// then, and a zero one makes the prediction rotate a still image by the bias (EuRoC V1_01: about
// 0.08 rad/s, 1.8 px per frame at 20 Hz), which the RANSAC then refuses good tracks against (30 of
// about 150 of a still scene); the tracker now goes without a prediction until then. Here: Newer
// College layout, hall, 4 s standing still; CLIC's tracker on the rendered images. The
// simulator's clean images keep their tracks through a 0.08-0.15 rad/s error (99.8 %); a 0.4 rad/s
// bias about the optical axis (a roll the RANSAC's translation model cannot take up) shows it:
// with the zero-bias prediction 58 % of the tracks were kept from image to image.
#include <gtest/gtest.h>

#include <cstdio>
#include <map>
#include <string>

#include "clic/common/config.h"
#include "clic/estimator/estimator.h"
#include "clic/estimator/options_io.h"
#include "clic/sim/simulator.h"
#include "support/sim_feeder.h"

namespace clic {
namespace {

TEST(TrackerBeforeInit, AStillSceneKeepsItsTracksWithALargeUnknownGyroBias) {
  sim::SimulatorOptions o;
  o.layout = "ncd";
  o.scene = sim::ScenePreset::kHall;
  o.motion.kind = sim::MotionKind::kHandheld;
  o.motion.duration_s = 4.5;
  o.motion.still_s = 4.0;
  o.seed = 4;
  o.accel_bias = Eigen::Vector3d::Zero();
  Config cfg = Config::FromFile(std::string(CLIC_SOURCE_DIR) + "/config/ncd/clic.yaml");
  // Such a bias is static (0.05 rad/s per axis by default); 2 s standing still before the initialization.
  cfg.ApplyOverrides({"init.max_gyro_mean=0.5", "init.window_s=2.0"});
  const estimator::EstimatorOptions options = estimator::LoadEstimatorOptions(cfg);
  ASSERT_TRUE(options.camera.has_value());
  o.gyro_bias = 0.4 * options.camera->T_imu_cam.linear().col(2);
  sim::Simulator sim;
  std::string error;
  ASSERT_TRUE(sim.Init(o, &error)) << error;
  ASSERT_TRUE(sim.InitialGyroBias().isApprox(*o.gyro_bias));
  estimator::Estimator est(options, Logger(nullptr, LogLevel::kWarn));
  est.RecordTrackedFrames(true);
  test::Feeder feeder(&est, o.start_stamp_ns);
  feeder.images = true;
  sim.Run(&feeder);
  est.FinishTracking();
  // Standing still every feature stays: of those of an image, how many the next one keeps.
  std::map<uint64_t, int> previous;
  long offered = 0, kept = 0;
  int frames = 0;
  ASSERT_FALSE(feeder.poses.empty());
  const int64_t init_ns = feeder.poses.front().t_ns;  // the first pose: the IMU initialized there
  std::printf("initialized at %.2f s\n", NsToSec(init_ns - o.start_stamp_ns));
  for (const visual::TrackedFrame& f : est.TakeTrackedFrames()) {
    if (f.t_ns > init_ns) break;
    std::map<uint64_t, int> now;
    for (const visual::Feature& feature : f.features) now[feature.id] = 1;
    if (!previous.empty()) {
      offered += static_cast<long>(previous.size());
      for (const auto& [id, one] : previous) kept += now.count(id);
      ++frames;
    }
    previous = std::move(now);
  }
  ASSERT_GT(frames, 20);
  const double share = static_cast<double>(kept) / static_cast<double>(offered);
  std::printf("standing still: %ld of %ld tracks kept from image to image (%.2f %%) over %d images\n", kept, offered,
              100.0 * share, frames);
  EXPECT_GT(share, 0.995);
}

}  // namespace
}  // namespace clic
