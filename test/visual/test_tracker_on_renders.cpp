// The visual front end on images rendered by the simulator, scored against the scene itself:
// where a tracked feature should be (its surface point, projected into the next camera), and
// what depth triangulation from ground-truth poses recovers.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <map>

#include "clic/sim/simulator.h"
#include "clic/visual/feature_tracker.h"
#include "clic/visual/triangulation.h"
#include "support/scene_truth.h"

namespace clic {
namespace {

struct Rendered {
  std::vector<int64_t> t_ns;
  std::vector<Eigen::Isometry3d> T_w_c;
  std::vector<visual::TrackedFrame> frames;
  double track_ms = 0.0;
};

/// Renders `count` frames at the camera rate from `start_s` and tracks them (gyro prediction from
/// the true rotation, as the estimator gives it from the IMU).
Rendered RenderAndTrack(const sim::Simulator& sim, double start_s, int count, bool predict) {
  std::string error;
  const sim::CameraSpec& spec = sim.Layout().camera;
  const auto renderer = sim::CameraRenderer::Create(spec, &error);
  EXPECT_TRUE(renderer) << error;
  auto model = std::shared_ptr<visual::CameraModel>(visual::MakeCameraModel(spec.params, &error));
  visual::TrackerOptions o;
  o.mask_radius = spec.mask_radius;
  visual::FeatureTracker tracker(o, model);
  Rendered r;
  const int64_t period = SecToNs(1.0 / spec.rate_hz);
  std::vector<Image> images;
  for (int i = 0; i < count; ++i) {
    const int64_t t = SecToNs(start_s) + i * period;
    const auto pose = sim.GroundTruth().PoseAt(t);
    r.T_w_c.push_back(Eigen::Translation3d(pose->p_w_b) * pose->q_w_b * spec.T_imu_cam);
    r.t_ns.push_back(t);
    const sim::ImageFrame f = renderer->Render(sim.GetScene(), sim.GroundTruth(), i, t, 7, true, 2);
    images.push_back(Image{t, f.width, f.height, f.pixels, {}});
  }
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < count; ++i) {
    std::optional<Eigen::Quaterniond> R;
    if (predict && i > 0) R = Eigen::Quaterniond(r.T_w_c[i - 1].linear().transpose() * r.T_w_c[i].linear());
    r.frames.push_back(tracker.Track(images[i], R));
  }
  r.track_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  r.track_ms /= count;
  return r;
}

using test::SurfacePoint;

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<size_t>(q * (v.size() - 1))];
}

struct TrackScore {
  double fraction_tracked = 0.0;  ///< of the features of a frame, those found in the next
  double median_px = 0.0, p95_px = 0.0;
  int checked = 0;
  /// The tracked flow's error along the true flow, relative to it (sum e.f / sum |f|^2): a
  /// track held back (negative) makes the camera see less motion than there was.
  double flow_scale_error = 0.0;
};

TrackScore Score(const sim::Simulator& sim, const Rendered& r) {
  std::string error;
  const auto model = visual::MakeCameraModel(sim.Layout().camera.params, &error);
  TrackScore s;
  std::vector<double> errors;
  int64_t kept = 0, total = 0;
  double along = 0.0, flow_sq = 0.0;
  for (size_t i = 0; i + 1 < r.frames.size(); ++i) {
    std::map<uint64_t, Eigen::Vector2d> next;
    for (const auto& f : r.frames[i + 1].features) next[f.id] = f.uv;
    for (const auto& f : r.frames[i].features) {
      ++total;
      const auto it = next.find(f.id);
      if (it == next.end()) continue;
      ++kept;
      const auto X = SurfacePoint(sim, *model, r.T_w_c[i], f.uv);
      if (!X) continue;
      const Eigen::Vector3d p_c = r.T_w_c[i + 1].inverse() * *X;
      Eigen::Vector2d expected;
      if (!model->Project(p_c, &expected)) continue;
      // Occluded in the next frame: its own ray meets a nearer surface.
      const auto seen = SurfacePoint(sim, *model, r.T_w_c[i + 1], expected);
      if (!seen || (*seen - *X).norm() > 0.05 * p_c.norm() + 0.05) continue;
      errors.push_back((it->second - expected).norm());
      along += (it->second - expected).dot(expected - f.uv);
      flow_sq += (expected - f.uv).squaredNorm();
    }
  }
  s.fraction_tracked = total ? static_cast<double>(kept) / total : 0.0;
  s.median_px = Percentile(errors, 0.5);
  s.p95_px = Percentile(errors, 0.95);
  s.checked = static_cast<int>(errors.size());
  s.flow_scale_error = flow_sq > 0.0 ? along / flow_sq : 0.0;
  return s;
}

sim::Simulator MakeSim(const std::string& layout, sim::ScenePreset scene, sim::MotionKind motion) {
  sim::SimulatorOptions o;
  o.layout = layout;
  o.scene = scene;
  o.motion.kind = motion;
  o.motion.duration_s = 8.0;
  o.seed = 3;
  sim::Simulator s;
  std::string error;
  EXPECT_TRUE(s.Init(o, &error)) << error;
  return s;
}

// Bounds: measured 85.2 % tracked, median 0.20 px, p95 1.01 px (fisheye, shaky walk, 20 Hz);
// 93.7 %, 0.10 px, 0.77 px (pinhole, drone, 10 Hz); each with a margin for other seeds.
/// Tracks 30 rendered frames of a sequence and checks the score against the bounds.
TrackScore ExpectTracking(const char* name, const sim::Simulator& sim, double min_fraction, double max_median_px,
                          double max_p95_px) {
  const Rendered r = RenderAndTrack(sim, 3.0, 30, true);
  const TrackScore s = Score(sim, r);
  std::printf("%s: %.1f %% tracked, error median %.3f px, p95 %.3f px (%d), flow %+.2f %%, %.2f ms/frame\n", name,
              100 * s.fraction_tracked, s.median_px, s.p95_px, s.checked, 100 * s.flow_scale_error, r.track_ms);
  EXPECT_GT(s.checked, 1000);
  EXPECT_GT(s.fraction_tracked, min_fraction);
  EXPECT_LT(s.median_px, max_median_px);
  EXPECT_LT(s.p95_px, max_p95_px);
  return s;
}

TEST(TrackerOnRenders, FisheyeHandheldOpenField) {
  ExpectTracking("lvi open field handheld", MakeSim("lvi", sim::ScenePreset::kOpenField, sim::MotionKind::kHandheld),
                 0.80, 0.3, 1.5);
}

TEST(TrackerOnRenders, PinholeDroneHall) {
  ExpectTracking("viral hall drone", MakeSim("viral", sim::ScenePreset::kHall, sim::MotionKind::kDrone), 0.88, 0.2,
                 1.2);
}

TEST(TrackerOnRenders, TheFisheyeCircleDoesNotHoldTracksBack) {
  // A straight drive at 5 m/s through a tunnel, LVI-SAM's fisheye: the walls stream past the
  // edge of its image circle. A feature whose KLT window reaches over that edge follows the
  // static black border instead of the wall: with the circle itself as the limit 2 % of the
  // tracks lagged by 7-17 px and the flow came out 4.2 % short (the camera saw less motion than
  // there was; 88.5 % tracked); with the window kept inside it 0.4 % (90.5 % tracked).
  const TrackScore s = ExpectTracking("lvi tunnel straight", MakeSim("lvi", sim::ScenePreset::kTunnel, sim::MotionKind::kStraight),
                                      0.85, 0.3, 1.5);
  EXPECT_GT(s.flow_scale_error, -0.015);
}

TEST(TriangulationOnRenders, GroundTruthPosesRecoverDepth) {
  const sim::Simulator sim = MakeSim("lvi", sim::ScenePreset::kOpenField, sim::MotionKind::kHandheld);
  const Rendered r = RenderAndTrack(sim, 3.0, 30, true);
  std::string error;
  const auto model = visual::MakeCameraModel(sim.Layout().camera.params, &error);
  // Tracks over 10 frames (0.5 s of walking): triangulate, compare with the surface point.
  std::map<uint64_t, std::vector<std::pair<size_t, Eigen::Vector2d>>> tracks;
  for (size_t i = 10; i < 20; ++i) {
    for (const auto& f : r.frames[i].features) tracks[f.id].emplace_back(i, f.uv);
  }
  std::vector<double> rel_errors;
  int no_surface = 0;  // anchor pixel on a silhouette: its ray misses the scene (no truth to compare)
  for (const auto& [id, obs] : tracks) {
    if (obs.size() < 10) continue;
    std::vector<Eigen::Isometry3d> poses;
    std::vector<Eigen::Vector3d> bearings;
    for (const auto& [i, uv] : obs) {
      Eigen::Vector3d f;
      ASSERT_TRUE(model->Lift(uv, &f));
      poses.push_back(r.T_w_c[i]);
      bearings.push_back(f);
    }
    if (visual::MaxRayAngle(poses, bearings) < 1.0 * M_PI / 180.0) continue;  // as the estimator requires
    const auto X = SurfacePoint(sim, *model, poses[0], obs[0].second);
    const auto p = visual::TriangulateRays(poses, bearings);
    ASSERT_TRUE(p);
    if (!X) {
      ++no_surface;
      continue;
    }
    const double depth = (*X - poses[0].translation()).norm();
    rel_errors.push_back((*p - *X).norm() / depth);
  }
  std::printf("triangulated %zu landmarks (%d on silhouettes): relative error median %.4f, p90 %.4f\n",
              rel_errors.size(), no_surface, Percentile(rel_errors, 0.5), Percentile(rel_errors, 0.9));
  EXPECT_GT(rel_errors.size(), 30u);
  EXPECT_LE(no_surface, static_cast<int>(rel_errors.size()) / 10);
  // Measured: 48 landmarks, median 2.9 %, p90 8.3 % (rays >= 1 deg apart over 0.5 s of walking).
  EXPECT_LT(Percentile(rel_errors, 0.5), 0.05);
  EXPECT_LT(Percentile(rel_errors, 0.9), 0.15);
}

TEST(Triangulation, ExactRaysGiveThePoint) {
  const Eigen::Vector3d X(3.0, -1.0, 7.0);
  std::vector<Eigen::Isometry3d> poses;
  std::vector<Eigen::Vector3d> bearings;
  for (int i = 0; i < 4; ++i) {
    Eigen::Isometry3d T = Eigen::Translation3d(0.3 * i, 0.1 * i * i, -0.2 * i) *
                          Eigen::AngleAxisd(0.1 * i, Eigen::Vector3d(0.2, 1.0, 0.1).normalized());
    poses.push_back(T);
    bearings.push_back((T.inverse() * X).normalized());
  }
  const auto p = visual::TriangulateRays(poses, bearings);
  ASSERT_TRUE(p);
  EXPECT_LT((*p - X).norm(), 1e-9);
  // Parallel rays (the same ray twice) cannot be triangulated.
  EXPECT_FALSE(visual::TriangulateRays({poses[0], poses[0]}, {bearings[0], bearings[0]}));
  EXPECT_FALSE(visual::TriangulateRays({poses[0]}, {bearings[0]}));
}

}  // namespace
}  // namespace clic
