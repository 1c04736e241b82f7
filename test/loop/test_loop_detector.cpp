// Loop detection: the candidate search by position and gaps, and the ICP verification against a
// submap -- a known pose error recovered and accepted; a keyscan of other structure refused.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "clic/lidar/voxel.h"
#include "clic/loop/loop_detector.h"

namespace clic::loop {
namespace {

/// Points on a structured scene: the ground, two long walls, and boxes whose layout depends on
/// `variant` (points in the world frame, within `range` of `center`).
std::vector<Eigen::Vector3d> ScenePoints(const Eigen::Vector3d& center, int variant, double range, std::mt19937* rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> noise(0.0, 0.01);
  std::vector<Eigen::Vector3d> out;
  const auto keep = [&](const Eigen::Vector3d& p) {
    if ((p - center).head<2>().norm() < range) out.push_back(p + Eigen::Vector3d(noise(*rng), noise(*rng), noise(*rng)));
  };
  for (int i = 0; i < 6000; ++i) {
    const double x = center.x() + range * u(*rng), y = center.y() + range * u(*rng);
    keep({x, y, 0.0});                                               // ground
    keep({x, variant == 0 ? 8.0 : 5.0, 1.5 + 1.5 * u(*rng)});        // walls
    keep({x, variant == 0 ? -8.0 : -11.0, 1.5 + 1.5 * u(*rng)});
  }
  // Boxes (2 x 2 x 3 m) every 7 m along x, offset by the variant; their faces give x and yaw.
  for (double bx = -70.0; bx <= 70.0; bx += 7.0) {
    const double cx = bx + (variant == 0 ? 0.0 : 3.0), cy = variant == 0 ? 4.0 : -6.0;
    for (int i = 0; i < 400; ++i) {
      const double a = u(*rng), b = 1.5 + 1.5 * u(*rng);
      keep({cx - 1.0, cy + a, b});
      keep({cx + 1.0, cy + a, b});
      keep({cx + a, cy - 1.0, b});
      keep({cx + a, cy + 1.0, b});
    }
  }
  return out;
}

Eigen::Isometry3d PoseAt(double x, double yaw) {
  return Eigen::Translation3d(x, 0.0, 1.0) * Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ());
}

/// A drive along x: keyscans every 1 m of the variant-0 scene, then the current keyscan.
std::vector<Keyscan> Drive(const Eigen::Isometry3d& current_true, const Eigen::Isometry3d& current_estimated, int variant) {
  std::mt19937 rng(3);
  LoopOptions o;
  std::vector<Keyscan> ks;
  for (int k = 0; k < 60; ++k) {
    Keyscan s;
    s.t_ns = k * 1000000000LL;
    s.T_w_i = PoseAt(-30.0 + k, 0.0);
    s.points_i = std::make_shared<const std::vector<Eigen::Vector3f>>(
        lidar::PointsInFrame(ScenePoints(s.T_w_i.translation(), 0, 25.0, &rng), s.T_w_i, o.keyscan_voxel));
    s.path_m = k;
    ks.push_back(s);
  }
  Keyscan cur;
  cur.t_ns = 200000000000LL;
  cur.T_w_i = current_estimated;
  // Seen from the true pose, stored as if taken at the estimated one.
  cur.points_i = std::make_shared<const std::vector<Eigen::Vector3f>>(
      lidar::PointsInFrame(ScenePoints(current_true.translation(), variant, 25.0, &rng), current_true, o.keyscan_voxel));
  cur.path_m = 300.0;
  ks.push_back(cur);
  return ks;
}

TEST(LoopDetector, FindsTheNearestOldEnoughKeyscan) {
  std::vector<Keyscan> ks(100);
  for (int k = 0; k < 100; ++k) {
    ks[k].t_ns = k * 1000000000LL;
    ks[k].T_w_i = PoseAt(k < 50 ? k : 99 - k, 0.0);  // out to 49 m and back
  }
  LoopOptions o;
  o.min_time_gap_s = 30.0;
  o.min_index_gap = 50;
  o.search_radius = 10.0;
  // Keyscan 99 is at x = 0: keyscan 0 is the nearest old enough.
  EXPECT_EQ(FindCandidate(ks, 99, o), std::optional<int>(0));
  // Keyscan 80 (x = 19): keyscans 19 and 20 are near but too recent (index gap 50 from 80 is 30).
  EXPECT_EQ(FindCandidate(ks, 80, o), std::optional<int>(19));
  o.min_index_gap = 70;
  EXPECT_EQ(FindCandidate(ks, 80, o), std::optional<int>(10));  // the nearest among 0..10 (x = 10)
  o.search_radius = 5.0;
  EXPECT_FALSE(FindCandidate(ks, 80, o));  // x = 10 is 9 m away
}

TEST(LoopDetector, IcpRecoversAKnownPoseErrorAndAccepts) {
  const Eigen::Isometry3d truth = PoseAt(0.3, 0.02);
  // The odometry's estimate after a drift: 0.4 m and 35 mrad off.
  const Eigen::Isometry3d estimated = Eigen::Translation3d(0.3, -0.2, 0.05) * truth * Eigen::AngleAxisd(0.035, Eigen::Vector3d::UnitZ());
  const std::vector<Keyscan> ks = Drive(truth, estimated, 0);
  LoopOptions o;
  o.min_index_gap = 5;  // the drive's keyscans are all old: the submap is 20 .. 40
  const IcpResult r = VerifyLoop(ks, 60, 30, o);
  const double dp = (r.T_w_i.translation() - truth.translation()).norm();
  const double dr = Eigen::AngleAxisd(truth.linear().transpose() * r.T_w_i.linear()).angle();
  std::printf("aligned: %.4f m, %.5f rad from the truth (estimate %.3f m off); rms %.4f m, %.1f %% on planes, %d iterations\n",
              dp, dr, (estimated.translation() - truth.translation()).norm(), r.rms, 100.0 * r.inlier_ratio, r.iterations);
  EXPECT_TRUE(r.accepted) << r.reason;
  // Measured: 0.0012 m, 0.00002 rad; rms 0.015 m (1 cm noise), 98 % on planes, 4 iterations.
  EXPECT_LT(dp, 0.02);
  EXPECT_LT(dr, 0.003);
}

TEST(LoopDetector, AppliesNoCorrectionWithinTheIcpsNoise) {
  // The odometry 1 cm and 1 mrad off: the ICP aligns the keyscan, but what it would correct is no
  // more than its own noise (the scene's points have 1 cm of it); with the gate off it is applied.
  const Eigen::Isometry3d truth = PoseAt(0.3, 0.02);
  const Eigen::Isometry3d estimated = Eigen::Translation3d(0.01, 0.0, 0.0) * truth * Eigen::AngleAxisd(0.001, Eigen::Vector3d::UnitZ());
  const std::vector<Keyscan> ks = Drive(truth, estimated, 0);
  LoopOptions o;
  o.min_index_gap = 5;
  const IcpResult r = VerifyLoop(ks, 60, 30, o);
  std::printf("1 cm off: correction %.4f m, %.5f rad: %s\n", r.correction_m, r.correction_rad,
              r.accepted ? "applied" : r.reason);
  EXPECT_FALSE(r.accepted);
  EXPECT_TRUE(r.within_noise) << r.reason;
  o.min_correction_m = 0.0;
  o.min_correction_rad = 0.0;
  EXPECT_TRUE(VerifyLoop(ks, 60, 30, o).accepted);
}

TEST(LoopDetector, IcpRefusesAKeyscanOfOtherStructure) {
  // The same place by position, but walls, boxes and their spacing elsewhere: no loop.
  const Eigen::Isometry3d truth = PoseAt(0.3, 0.0);
  const std::vector<Keyscan> ks = Drive(truth, truth, 1);
  LoopOptions o;
  o.min_index_gap = 5;
  const IcpResult r = VerifyLoop(ks, 60, 30, o);
  std::printf("other structure: rms %.4f m, %.1f %% on planes, correction %.3f m: %s\n", r.rms, 100.0 * r.inlier_ratio,
              r.correction_m, r.accepted ? "accepted" : r.reason);
  // Measured: rms 0.103 m with 69 % on planes (the ground and whatever crosses the other walls).
  EXPECT_FALSE(r.accepted);
}

}  // namespace
}  // namespace clic::loop
