// The odometry the node publishes at the IMU rate (Session::Predicted: the last solved window
// propagated with the IMU) is on the LiDAR clock: with an IMU time offset t_I, a sample stamped
// s is at s + t_I, and the predicted pose there is the truth's.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <unistd.h>
#include <vector>

#include "clic/common/config.h"
#include "clic/estimator/options_io.h"
#include "clic/estimator/session.h"
#include "clic/sim/simulator.h"
#include "support/sim_feeder.h"

namespace clic {
namespace {

/// The rotation error RMSE (deg) after the positions' SE(3) alignment (Umeyama, no scale).
double RotationRmseDeg(const std::vector<spline::TimedPose>& est, const spline::CubicTrajectory& truth, int64_t base) {
  Eigen::Matrix3Xd a(3, est.size()), b(3, est.size());
  for (size_t i = 0; i < est.size(); ++i) {
    a.col(i) = est[i].p_w_b;
    b.col(i) = truth.PoseAt(est[i].t_ns - base)->p_w_b;
  }
  const Eigen::Quaterniond R(Eigen::Matrix3d(Eigen::umeyama(a, b, false).topLeftCorner<3, 3>()));
  double sum = 0.0;
  for (const auto& p : est) {
    const double angle = (R * p.q_w_b).angularDistance(truth.PoseAt(p.t_ns - base)->q_w_b);
    sum += angle * angle;
  }
  return std::sqrt(sum / static_cast<double>(est.size())) * 180.0 / M_PI;
}

/// Feeds a session and records its prediction after every IMU sample that reached one.
class PredictionRecorder : public test::Feeder {
 public:
  PredictionRecorder(estimator::Session* session, int64_t base) : Feeder(session, base), session_(session) {}
  void Imu(const sim::ImuSample& s, int64_t stamp_ns, int64_t t_ns) override {
    Feeder::Imu(s, stamp_ns, t_ns);
    const auto& x = session_->Predicted();
    if (!x || session_->PredictedStamp() != stamp_ns) return;
    predicted.push_back({x->t_ns, x->q_w_i, x->p_w_i});
  }
  std::vector<spline::TimedPose> predicted;

 private:
  estimator::Session* session_;
};

struct Result {
  double predicted_ape = 1e9;  ///< m, SE(3)-aligned against the truth at each prediction's time
  double rotation_rmse_deg = 1e9;  ///< of the rotation relative to the last solved window's
  size_t predictions = 0;
};

/// The VIRAL-layout hall drone (12 s), CLIO with the true t_I in the config (the simulator's IMU
/// stamps are true time + imu_stamp_offset, so t_I = -imu_stamp_offset).
Result RunWithImuOffset(double imu_stamp_offset) {
  sim::SimulatorOptions o;
  o.layout = "viral";
  o.scene = sim::ScenePreset::kHall;
  o.motion.kind = sim::MotionKind::kDrone;
  o.motion.duration_s = 12.0;
  o.motion.jitter = 1.0;  // 4-20 Hz shaking: a sample taken 10 ms off shows
  o.camera = false;
  o.num_lidars = 1;
  o.seed = 5;
  o.imu_time_offset = imu_stamp_offset;
  sim::Simulator sim;
  std::string error;
  EXPECT_TRUE(sim.Init(o, &error)) << error;
  Config cfg = Config::FromFile(std::string(CLIC_SOURCE_DIR) + "/config/viral/clio.yaml");
  cfg.ApplyOverrides({"imu.time_offset=" + std::to_string(-imu_stamp_offset)});
  estimator::SessionOptions so;
  so.out_dir = (std::filesystem::temp_directory_path() / ("clic_odometry_" + std::to_string(::getpid()))).string();
  Result r;
  {
    estimator::Session session(estimator::LoadEstimatorOptions(cfg), so, cfg.EffectiveYaml(),
                               Logger(nullptr, LogLevel::kWarn));
    PredictionRecorder feeder(&session, o.start_stamp_ns);
    sim.Run(&feeder);
    session.Finish(1.0);
    r.predictions = feeder.predicted.size();
    if (!feeder.predicted.empty()) {
      r.predicted_ape = test::Ape(feeder.predicted, sim.GroundTruth(), o.start_stamp_ns);
      r.rotation_rmse_deg = RotationRmseDeg(feeder.predicted, sim.GroundTruth(), o.start_stamp_ns);
    }
  }
  std::filesystem::remove_all(so.out_dir);
  return r;
}

TEST(Odometry, ThePredictionIsOnTheLidarClockWhateverTheImuTimeOffset) {
  const Result synced = RunWithImuOffset(0.0);
  const Result offset = RunWithImuOffset(-0.010);  // t_I = +10 ms
  std::cout << "predicted odometry APE: t_I 0 " << synced.predicted_ape * 1e3 << " mm, " << synced.rotation_rmse_deg
            << " deg (" << synced.predictions << " predictions); t_I 10 ms " << offset.predicted_ape * 1e3 << " mm, "
            << offset.rotation_rmse_deg << " deg (" << offset.predictions << ")\n";
  // About 2000 IMU samples at 200 Hz after the initialization, nearly all of them predicted.
  EXPECT_GT(synced.predictions, 1500u);
  EXPECT_GT(offset.predictions, 1500u);
  // Measured (jitter 1.0): t_I 0: 15.8 mm, 0.164 deg; t_I 10 ms: 14.5 mm, 0.163 deg. Propagated
  // with the stamps taken for LiDAR-clock times (the samples 10 ms off): 14.3 mm, 0.309 deg.
  EXPECT_LT(synced.predicted_ape, 0.030);
  EXPECT_LT(offset.predicted_ape, 1.2 * synced.predicted_ape + 0.0005);
  EXPECT_LT(offset.rotation_rmse_deg, 1.2 * synced.rotation_rmse_deg);
}

}  // namespace
}  // namespace clic
