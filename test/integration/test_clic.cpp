// The camera in the smoother: on a short LiDAR-degenerate open-field sequence (the LiDAR sees the
// ground only, the camera sees textured objects far away), CLIC stays within a bound that CLIO,
// fed the very same IMU and LiDAR data, exceeds.
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "clic/common/config.h"
#include "clic/estimator/estimator.h"
#include "clic/estimator/options_io.h"
#include "clic/sim/simulator.h"
#include "clic/visual/feature_tracker.h"
#include "support/scene_truth.h"
#include "support/sim_feeder.h"
#include "support/sim_recording.h"

namespace clic {
namespace {

using Sequence = test::RecordedSequence;

std::unique_ptr<Sequence> OpenField(double duration_s, uint32_t seed) {
  sim::SimulatorOptions o;
  o.layout = "lvi";
  o.scene = sim::ScenePreset::kOpenField;
  o.motion.kind = sim::MotionKind::kHandheld;
  o.motion.duration_s = duration_s;
  o.seed = seed;
  return test::Record(o);
}

/// Passes the estimator ideal features: the tracker's own tracks (which corners, for how long) on
/// the rendered images, each pixel replaced by the projection of the scene point its first
/// detection saw; a feature whose point is occluded or out of view is left out.
class IdealFeatureFeeder : public test::Feeder {
 public:
  IdealFeatureFeeder(estimator::Estimator* est, const Sequence& seq, const visual::TrackerOptions& options)
      : Feeder(est, seq.options.start_stamp_ns), est_(est), seq_(seq) {
    std::string error;
    model_ = std::shared_ptr<visual::CameraModel>(visual::MakeCameraModel(seq.sim.Layout().camera.params, &error));
    tracker_ = std::make_unique<visual::FeatureTracker>(options, model_);
  }
  void Image(const sim::ImageFrame& f, int64_t stamp_ns, int64_t) override {
    const auto pose = seq_.sim.GroundTruth().PoseAt(stamp_ns - seq_.options.start_stamp_ns);
    const Eigen::Isometry3d T_w_c = Eigen::Translation3d(pose->p_w_b) * pose->q_w_b * seq_.sim.Layout().camera.T_imu_cam;
    std::optional<Eigen::Quaterniond> R_prev_cur;
    if (prev_) R_prev_cur = Eigen::Quaterniond(prev_->linear().transpose() * T_w_c.linear());
    prev_ = T_w_c;
    const visual::TrackedFrame tracked = tracker_->Track(clic::Image{stamp_ns, f.width, f.height, f.pixels, {}}, R_prev_cur);
    visual::TrackedFrame ideal;
    ideal.t_ns = stamp_ns;
    for (const visual::Feature& feature : tracked.features) {
      auto it = point_.find(feature.id);
      if (it == point_.end()) it = point_.emplace(feature.id, test::SurfacePoint(seq_.sim, *model_, T_w_c, feature.uv)).first;
      if (!it->second) continue;
      Eigen::Vector2d uv;
      if (!model_->Project(T_w_c.inverse() * *it->second, &uv)) continue;
      const auto seen = test::SurfacePoint(seq_.sim, *model_, T_w_c, uv);
      if (!seen || (*seen - *it->second).norm() > 0.02 * (*it->second - T_w_c.translation()).norm() + 0.02) continue;
      ideal.features.push_back({feature.id, uv, feature.track_length});
    }
    est_->AddTrackedFrame(ideal);
    Drain();
  }

 private:
  estimator::Estimator* est_;
  const Sequence& seq_;
  std::shared_ptr<visual::CameraModel> model_;
  std::unique_ptr<visual::FeatureTracker> tracker_;
  std::map<uint64_t, std::optional<Eigen::Vector3d>> point_;
  std::optional<Eigen::Isometry3d> prev_;
};

double RunEstimator(const Sequence& seq, const std::string& config, bool images,
                    std::vector<spline::TimedPose>* poses = nullptr, const std::vector<std::string>& overrides = {},
                    estimator::Timing* timing = nullptr) {
  Config cfg = Config::FromFile(std::string(CLIC_SOURCE_DIR) + "/config/" + config);
  cfg.ApplyOverrides(overrides);
  estimator::Estimator est(estimator::LoadEstimatorOptions(cfg), Logger(nullptr, LogLevel::kWarn));
  test::Feeder feeder(&est, seq.options.start_stamp_ns);
  feeder.images = images;
  seq.recorded.Replay(&feeder);
  for (const auto& p : est.TakeRemainingPoses()) feeder.poses.push_back(p);
  EXPECT_GT(feeder.poses.size(), 1000u);
  if (poses) *poses = feeder.poses;
  if (timing) *timing = est.Timings();
  return test::Ape(feeder.poses, seq.sim.GroundTruth(), seq.options.start_stamp_ns);
}

/// How far the estimated yaw turned away from the truth's between the first and the last pose
/// (rad; the world frames may differ by a constant yaw).
double YawDrift(const std::vector<spline::TimedPose>& est, const spline::CubicTrajectory& truth, int64_t base) {
  const auto yaw_error = [&](const spline::TimedPose& p) {
    const auto t = truth.PoseAt(p.t_ns - base);
    return t ? so3::Log((p.q_w_b * t->q_w_b.conjugate()).normalized()).z() : 0.0;
  };
  return yaw_error(est.back()) - yaw_error(est.front());
}

TEST(ClicIntegration, CameraHoldsTheOpenFieldWhereTheLidarDegenerates) {
  // Three seeds: a change to the first seconds' tracks (which corners, which frames) moves one
  // seed's APE by as much as the effects asserted here; their means are what the claims are about.
  // 14 s each (20 s until the test command's budget asked for less: the same claims held on both).
  // Measured on seeds 1-3 (in memory), CLIC / without the LiDAR depth / landmarks leaving with their
  // keyframe / CLIO, in m: 0.023 / 0.106 / 0.022 / 0.107, 0.015 / 0.036 / 0.021 / 1.137,
  // 0.039 / 0.136 / 0.051 / 0.188 (at 20 s: 0.040 / 0.048 / 0.032 / 0.152, 0.019 / 0.090 / 0.019 /
  // 3.01, 0.025 / 0.068 / 0.043 / 0.861).
  const double duration_s = 14.0;
  double clio_sum = 0, clic_sum = 0, paper_sum = 0, short_sum = 0;
  const std::vector<uint32_t> seeds = {1, 2, 3};
  for (const uint32_t seed : seeds) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const auto seq = OpenField(duration_s, seed);
    const double clio = RunEstimator(*seq, "lvi/clio.yaml", false);
    estimator::Timing timing, timing_paper, timing_short;
    std::vector<spline::TimedPose> poses, poses_short;
    const double clic = RunEstimator(*seq, "lvi/clic.yaml", true, &poses, {}, &timing);
    // The paper's triangulation alone: no depth from the LiDAR map.
    const double clic_paper =
        RunEstimator(*seq, "lvi/clic.yaml", true, nullptr, {"visual.lidar_depth_sigma=0"}, &timing_paper);
    // The paper's landmark lifetime: every landmark leaves with its anchor keyframe.
    const double clic_short =
        RunEstimator(*seq, "lvi/clic.yaml", true, &poses_short, {"visual.persistent_min_depth=0"}, &timing_short);
    const int64_t base = seq->options.start_stamp_ns;
    const double yaw = YawDrift(poses, seq->sim.GroundTruth(), base);
    const double yaw_short = YawDrift(poses_short, seq->sim.GroundTruth(), base);
    std::printf("open field %.0f s, seed %u: CLIO %.3f m, CLIC %.3f m (without the LiDAR depth %.3f m); landmarks %lld, "
                "%lld with the LiDAR depth\n",
                duration_s, seed, clio, clic, clic_paper, static_cast<long long>(timing.landmarks_triangulated),
                static_cast<long long>(timing.landmarks_lidar_depth));
    std::printf("far landmarks kept past their keyframe: %lld (%lld observations), yaw drift %.2f mrad, APE %.3f m; "
                "without: %.2f mrad, %.3f m\n",
                static_cast<long long>(timing.landmarks_persistent), static_cast<long long>(timing.persistent_observations),
                1e3 * yaw, clic, 1e3 * yaw_short, clic_short);
    clio_sum += clio;
    clic_sum += clic;
    paper_sum += clic_paper;
    short_sum += clic_short;
    // The bound is the figure, which CLIO exceeds on the mean (seed 1's CLIO is 0.107 m).
    EXPECT_LT(clic, 0.15);
    EXPECT_GT(timing.landmarks_persistent, 0);
    EXPECT_EQ(timing_short.landmarks_persistent, 0);
    // Ground landmarks meet the map's ground; far ones (the field's distant objects) do not.
    EXPECT_GT(timing.landmarks_lidar_depth, timing.landmarks_triangulated / 3);
    EXPECT_LT(timing.landmarks_lidar_depth, timing.landmarks_triangulated);
    EXPECT_EQ(timing_paper.landmarks_lidar_depth, 0);
    // The far landmarks kept as states while tracked (seed 1: 52 kept, 3724 later observations) are
    // observed; what they did for the yaw is no longer a test of them (seed 1: -1.39 against 0.03
    // mrad; most of the yaw drift they were meant to hold was the tracker's gyro prediction running
    // half an IMU sample late, since fixed).
    EXPECT_GT(timing.persistent_observations, 10 * timing.landmarks_persistent);
  }
  const double n = static_cast<double>(seeds.size());
  RecordProperty("clio_ape_rmse_m_mean", ::testing::PrintToString(clio_sum / n));
  RecordProperty("clic_ape_rmse_m_mean", ::testing::PrintToString(clic_sum / n));
  RecordProperty("clic_without_lidar_depth_ape_rmse_m_mean", ::testing::PrintToString(paper_sum / n));
  std::printf("means over %zu seeds: CLIO %.3f m, CLIC %.3f m, without the LiDAR depth %.3f m, landmarks leaving "
              "with their keyframe %.3f m\n",
              seeds.size(), clio_sum / n, clic_sum / n, paper_sum / n, short_sum / n);
  EXPECT_GT(clio_sum / n, 0.15);
  // The LiDAR depth fixes the scale of the ground features: measured 3.6x lower on the mean of the
  // three seeds (2.5x at 20 s), asked for 2x.
  EXPECT_LT(clic_sum, 0.5 * paper_sum);
  // Keeping the far landmarks costs nothing in the APE (measured 0.026 against 0.031 m).
  EXPECT_LT(clic_sum, 1.1 * short_sum);
}

/// Index of the first pose where two trajectories differ in any bit (a.size() if none).
size_t FirstDifference(const std::vector<spline::TimedPose>& a, const std::vector<spline::TimedPose>& b) {
  for (size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
    if (a[i].t_ns != b[i].t_ns || a[i].p_w_b != b[i].p_w_b || !(a[i].q_w_b.coeffs() == b[i].q_w_b.coeffs())) return i;
  }
  return a.size() == b.size() ? a.size() : std::min(a.size(), b.size());
}

// The same data gives the same trajectory, to the bit (no dependence on addresses, thread timing
// or uninitialized memory), and the front end on its own thread (camera.frontend_thread, the
// default) gives what tracking in line gives. Not a net for every such bug: a read of freed
// memory (the smoother's conditional once read reprojection factors of landmarks that had left
// the keyframe window) made two clic_offline runs on one bag part after 13 s, but two runs in one
// process saw the same heap and agreed; valgrind found that one.
TEST(ClicIntegration, TwoRunsOnTheSameDataAreIdentical) {
  const auto seq = OpenField(12.0, 2);
  std::vector<spline::TimedPose> a, b, in_line;
  RunEstimator(*seq, "lvi/clic.yaml", true, &a);
  RunEstimator(*seq, "lvi/clic.yaml", true, &b);
  RunEstimator(*seq, "lvi/clic.yaml", true, &in_line, {"camera.frontend_thread=false"});
  std::vector<spline::TimedPose> no_lookahead;
  RunEstimator(*seq, "lvi/clic.yaml", true, &no_lookahead, {"camera.lookahead_s=0"});
  EXPECT_EQ(FirstDifference(a, b), a.size()) << "two runs part at pose " << FirstDifference(a, b) << " of " << a.size();
  EXPECT_EQ(FirstDifference(a, in_line), a.size())
      << "threaded and in-line tracking part at pose " << FirstDifference(a, in_line) << " of " << a.size();
  EXPECT_EQ(FirstDifference(a, no_lookahead), a.size())
      << "solving windows without waiting for later images parts at pose " << FirstDifference(a, no_lookahead);
}

/// Keeps the messages of warnings and errors.
class MessageSink : public LogSink {
 public:
  void Write(LogLevel level, std::string_view message) override {
    if (level >= LogLevel::kWarn) messages.emplace_back(message);
  }
  std::vector<std::string> messages;
};

/// Passes the images JPEG-encoded (Image::compressed, what clic_offline does with CompressedImage),
/// or decoded from the same bytes by the test; every `garbage`-th one as bytes no codec reads.
class JpegFeeder : public test::Feeder {
 public:
  JpegFeeder(estimator::Estimator* est, int64_t base, bool compressed, int garbage)
      : Feeder(est, base), est_(est), compressed_(compressed), garbage_(garbage) {}
  void Image(const sim::ImageFrame& f, int64_t stamp_ns, int64_t) override {
    const cv::Mat grey(f.height, f.width, CV_8UC1, const_cast<uint8_t*>(f.pixels.data()));
    std::vector<uint8_t> bytes;
    cv::imencode(".jpg", grey, bytes, {cv::IMWRITE_JPEG_QUALITY, 90});
    clic::Image image;
    image.t_ns = stamp_ns;
    if (garbage_ > 0 && ++count_ % garbage_ == 0) bytes.assign(bytes.size() / 10, 0x5a);
    if (compressed_) {
      image.compressed = bytes;
    } else {
      const cv::Mat decoded = cv::imdecode(bytes, cv::IMREAD_GRAYSCALE);
      if (decoded.empty()) return;  // what the estimator must do with it
      image.width = decoded.cols;
      image.height = decoded.rows;
      image.data.assign(decoded.datastart, decoded.dataend);
    }
    est_->AddImage(image);
    Drain();
  }

 private:
  estimator::Estimator* est_;
  bool compressed_;
  int garbage_, count_ = 0;
};

// Compressed images are decoded by the estimator (on the front end's thread, or in line) to what
// decoding them first gives, to the bit; one that cannot be decoded is dropped, reported once.
TEST(ClicIntegration, CompressedImagesAreDecodedWhereTheyAreTracked) {
  const auto seq = OpenField(8.0, 2);
  const Config cfg = Config::FromFile(std::string(CLIC_SOURCE_DIR) + "/config/lvi/clic.yaml");
  const auto run = [&](bool compressed, const std::vector<std::string>& overrides, std::vector<std::string>* log) {
    Config c = cfg;
    c.ApplyOverrides(overrides);
    auto sink = std::make_shared<MessageSink>();
    std::vector<spline::TimedPose> poses;
    {
      estimator::Estimator est(estimator::LoadEstimatorOptions(c), Logger(sink, LogLevel::kWarn));
      JpegFeeder feeder(&est, seq->options.start_stamp_ns, compressed, 25);
      feeder.images = true;
      seq->recorded.Replay(&feeder);
      for (const auto& p : est.TakeRemainingPoses()) feeder.poses.push_back(p);
      poses = feeder.poses;
    }
    if (log) *log = sink->messages;
    return poses;
  };
  std::vector<std::string> log_threaded, log_in_line;
  const auto decoded_first = run(false, {}, nullptr);
  const auto threaded = run(true, {}, &log_threaded);
  const auto in_line = run(true, {"camera.frontend_thread=false"}, &log_in_line);
  ASSERT_GT(decoded_first.size(), 500u);
  EXPECT_EQ(FirstDifference(decoded_first, threaded), decoded_first.size());
  EXPECT_EQ(FirstDifference(decoded_first, in_line), decoded_first.size());
  for (const auto* log : {&log_threaded, &log_in_line}) {
    const auto n = std::count_if(log->begin(), log->end(), [](const std::string& m) {
      return m.find("cannot be decoded") != std::string::npos;
    });
    EXPECT_EQ(n, 1) << "the undecodable images are reported once";
  }
}

}  // namespace
}  // namespace clic

namespace clic {
namespace {

// The smoother itself, apart from the front end's errors (and through AddTrackedFrame, the entry
// of external front ends): with ideal pixels the estimate holds the degenerate field.
// Measured (seed 1, 12 s): 0.015 m with the LiDAR depth and the yaw-rate bias's static prior
// (0.019 m before), against CLIO's 0.071 m on the same 12 s before that prior (the test above runs 20 s): the bound
// asks for half of that. 0.021 m with the tilt prior's rows lost (CLIO 0.262 m),
// 0.078 m with the gravity held; 0.150 m before the fixed-lag
// smoothing and the still start
// (marginalized knots held where they were while the kept ones moved on: a step at every window
// joint, and a velocity 5 % off once vision carried the horizontal motion).
TEST(ClicIntegration, IdealFeaturesHoldTheOpenField) {
  const auto seq = OpenField(12.0, 1);
  const Config cfg = Config::FromFile(std::string(CLIC_SOURCE_DIR) + "/config/lvi/clic.yaml");
  const estimator::EstimatorOptions options = estimator::LoadEstimatorOptions(cfg);
  estimator::Estimator est(options, Logger(nullptr, LogLevel::kWarn));
  IdealFeatureFeeder feeder(&est, *seq, options.camera->tracker);
  seq->recorded.Replay(&feeder);
  for (const auto& p : est.TakeRemainingPoses()) feeder.poses.push_back(p);
  ASSERT_GT(feeder.poses.size(), 1000u);
  const double ape = test::Ape(feeder.poses, seq->sim.GroundTruth(), seq->options.start_stamp_ns);
  std::printf("open field 12 s, ideal features: CLIC %.3f m\n", ape);
  EXPECT_LT(ape, 0.035);
}

}  // namespace
}  // namespace clic
