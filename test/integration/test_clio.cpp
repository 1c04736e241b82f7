// The LiDAR-inertial estimator on short simulated sequences, in memory (simulator -> core):
// the APE stays within bounds measured on these very sequences.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "clic/common/config.h"
#include "clic/estimator/estimator.h"
#include "clic/estimator/options_io.h"
#include "clic/sim/simulator.h"

namespace clic {
namespace {

/// Feeds the simulator's measurements, in recording order, to the estimator.
class Feeder : public sim::SimSink {
 public:
  Feeder(estimator::Estimator* est, int64_t base) : est_(est), base_(base) {}
  void Imu(const sim::ImuSample& s, int64_t, int64_t) override {
    est_->AddImu({base_ + s.t_ns, s.gyro, s.accel});
    Drain();
  }
  void Lidar(const sim::LidarScan& scan, int64_t, int64_t) override {
    LidarScan out;
    out.lidar = scan.lidar;
    out.start_ns = base_ + scan.start_ns;
    out.end_ns = out.start_ns;
    std::vector<uint32_t> per_ring(64, 0);  // unorganized: the order of appearance within each ring
    for (size_t i = 0; i < scan.points.size(); ++i) {
      const sim::LidarPoint& p = scan.points[i];
      if (!p.valid) continue;
      LidarPoint q;
      q.p = p.p;
      q.intensity = p.intensity;
      q.t_ns = base_ + p.t_ns;
      q.ring = p.ring;
      q.column = scan.height > 1 ? static_cast<uint32_t>(i % scan.width) : per_ring[p.ring]++;
      out.end_ns = std::max(out.end_ns, q.t_ns);
      out.points.push_back(q);
    }
    out.rings = scan.height > 1 ? scan.height : 16;
    est_->AddScan(out);
    Drain();
  }
  void Image(const sim::ImageFrame&, int64_t, int64_t) override {}
  void Prism(const Eigen::Vector3d&, int64_t, int64_t) override {}
  void Drain() {
    if (est_->Process() == 0) return;
    for (const auto& p : est_->TakeFinalPoses()) poses.push_back(p);
  }
  std::vector<spline::TimedPose> poses;

 private:
  estimator::Estimator* est_;
  int64_t base_;
};

/// APE RMSE (m) after SE(3) alignment (Umeyama, no scale) against the ground-truth spline.
double Ape(const std::vector<spline::TimedPose>& est, const spline::CubicTrajectory& truth, int64_t base) {
  Eigen::Matrix3Xd a(3, est.size()), b(3, est.size());
  for (size_t i = 0; i < est.size(); ++i) {
    a.col(i) = est[i].p_w_b;
    b.col(i) = truth.PoseAt(est[i].t_ns - base)->p_w_b;
  }
  const Eigen::Matrix4d T = Eigen::umeyama(a, b, false);
  const Eigen::Matrix3Xd aligned = (T.topLeftCorner<3, 3>() * a).colwise() + T.topRightCorner<3, 1>();
  return std::sqrt((aligned - b).colwise().squaredNorm().mean());
}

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
  Feeder feeder(&est, o.start_stamp_ns);
  sim.Run(&feeder);
  for (const auto& p : est.TakeRemainingPoses()) feeder.poses.push_back(p);
  EXPECT_GT(feeder.poses.size(), 1300u);  // 100 Hz over ~14 s after the 0.5 s initialization
  return Ape(feeder.poses, sim.GroundTruth(), o.start_stamp_ns);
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
