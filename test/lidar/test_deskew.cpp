#include "clic/lidar/deskew.h"

#include <gtest/gtest.h>

#include "support/numeric.h"

namespace clic::lidar {
namespace {

TEST(Deskew, AKnownMotionRestoresAKnownScan) {
  // A spinning sensor moving fast along a curve; a static world; each point measured at its own
  // time. Deskewed to the scan start, the points are what the sensor would see from there at once.
  std::mt19937 rng(151);
  spline::CubicTrajectory traj(30000000, 0);
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  for (int i = 0; i < 10; ++i) {
    traj.PushKnot(q, p);
    q = so3::Plus(q, Eigen::Vector3d(0.02, -0.01, 0.09));  // 3 rad/s yaw
    p += Eigen::Vector3d(0.1, 0.03, 0.0);                   // 3.3 m/s
  }
  Eigen::Isometry3d T_i_l = Eigen::Translation3d(0.1, -0.2, 0.3) * Eigen::Quaterniond(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitY()));
  const int64_t t_start = 10000000, period = 100000000;
  std::vector<LidarPoint> scan;
  std::vector<Eigen::Vector3d> world;
  for (int k = 0; k < 1000; ++k) {
    LidarPoint pt;
    pt.t_ns = t_start + period * k / 1000;
    const Eigen::Vector3d x_w = test::RandomVector(rng, 10.0);
    const spline::Pose pose = *traj.PoseAt(pt.t_ns);
    const Eigen::Isometry3d T_w_l = Eigen::Translation3d(pose.p_w_b) * pose.q_w_b * T_i_l;
    pt.p = (T_w_l.inverse() * x_w).cast<float>();
    scan.push_back(pt);
    world.push_back(x_w);
  }
  const spline::Pose start = *traj.PoseAt(t_start);
  const Eigen::Isometry3d T_l_w = (Eigen::Translation3d(start.p_w_b) * start.q_w_b * T_i_l).inverse();
  size_t clamped = 1;
  const auto deskewed = Deskew(scan, traj, T_i_l, t_start, &clamped);
  ASSERT_EQ(deskewed.size(), scan.size());
  EXPECT_EQ(clamped, 0u);
  double worst = 0.0, skew = 0.0;
  for (size_t k = 0; k < scan.size(); ++k) {
    worst = std::max(worst, (deskewed[k] - T_l_w * world[k]).norm());
    skew = std::max(skew, (scan[k].p.cast<double>() - T_l_w * world[k]).norm());
  }
  EXPECT_LT(worst, 1e-5);  // float storage of the raw points
  EXPECT_GT(skew, 0.3);    // without deskewing the scan is off by decimetres
  const auto w = ToWorld(scan, traj, T_i_l);
  for (size_t k = 0; k < scan.size(); ++k) EXPECT_LT((w[k] - world[k]).norm(), 1e-5);
  EXPECT_TRUE(Deskew(scan, traj, T_i_l, traj.MaxTimeNs() + 1).empty());
}

}  // namespace
}  // namespace clic::lidar
