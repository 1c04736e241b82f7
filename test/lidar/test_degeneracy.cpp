// PlaneInformation: the information point-to-plane residuals carry about a pose, and its weakest
// directions, on the geometries where a LiDAR cannot see along: a tunnel, an open field.
#include "clic/lidar/degeneracy.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace clic::lidar {
namespace {

/// Points of a 10 m wide, 6 m high tunnel along x (walls y = +-5, floor z = 0, ceiling z = 6)
/// seen from (0, 0, 1), x in [-30, 30].
PlaneInformation Tunnel(int per_surface, std::mt19937* rng) {
  std::uniform_real_distribution<double> x(-30.0, 30.0), y(-5.0, 5.0), z(0.0, 6.0);
  const Eigen::Vector3d body(0, 0, 1);
  PlaneInformation info;
  for (int i = 0; i < per_surface; ++i) {
    info.Add(Eigen::Vector3d(x(*rng), 5.0, z(*rng)) - body, -Eigen::Vector3d::UnitY());
    info.Add(Eigen::Vector3d(x(*rng), -5.0, z(*rng)) - body, Eigen::Vector3d::UnitY());
    info.Add(Eigen::Vector3d(x(*rng), y(*rng), 0.0) - body, Eigen::Vector3d::UnitZ());
    info.Add(Eigen::Vector3d(x(*rng), y(*rng), 6.0) - body, -Eigen::Vector3d::UnitZ());
  }
  return info;
}

TEST(PlaneInformation, ATunnelLeavesItsAxisUnconstrainedAndTheRotationConstrained) {
  std::mt19937 rng(1);
  const Localizability l = Tunnel(200, &rng).Analyze();
  EXPECT_EQ(l.points, 800);
  EXPECT_NEAR(std::abs(l.translation.axis.x()), 1.0, 1e-9);
  EXPECT_LT(l.translation.ratio, 1e-12);
  // Across the axis the walls and the floor and ceiling: half of the points' worth each.
  EXPECT_NEAR(l.translation_eigenvalues(1), 400.0, 1e-6);
  EXPECT_NEAR(l.translation_eigenvalues(2), 400.0, 1e-6);
  // Every rotation is seen: the roll (the weakest, about the axis) tilts the walls by the points'
  // heights and the floor and ceiling by their offsets across, E[(z - 1)^2] = 7 m^2 on each wall,
  // E[y^2] = 8.3 m^2 on floor and ceiling: about 6100 m^2 over the 800 points; pitch and yaw
  // move the points 30 m along the axis much more.
  EXPECT_NEAR(std::abs(l.rotation.axis.x()), 1.0, 0.05);
  EXPECT_NEAR(l.rotation.eigenvalue, 6133.0, 600.0);
}

TEST(PlaneInformation, SparseFeaturesAcrossTheAxisGiveItTheirShare) {
  std::mt19937 rng(2);
  PlaneInformation info = Tunnel(200, &rng);
  // Eight points on the face of a cabinet across the axis (normal -x).
  for (int i = 0; i < 8; ++i) info.Add(Eigen::Vector3d(12.0, 4.0 + 0.1 * i, 0.5), -Eigen::Vector3d::UnitX());
  const Localizability l = info.Analyze();
  EXPECT_NEAR(std::abs(l.translation.axis.x()), 1.0, 1e-9);
  EXPECT_NEAR(l.translation.eigenvalue, 8.0, 1e-6);
  EXPECT_NEAR(l.translation.ratio, 8.0 / 400.0, 1e-6);
}

TEST(PlaneInformation, AnOpenFieldLeavesTheGroundPlaneAndTheYawUnconstrained) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-20.0, 20.0);
  PlaneInformation info;
  for (int i = 0; i < 500; ++i) info.Add(Eigen::Vector3d(u(rng), u(rng), -1.8), Eigen::Vector3d::UnitZ(), 4.0);
  const Localizability l = info.Analyze();
  EXPECT_NEAR(l.translation.axis.z(), 0.0, 1e-9);  // some direction in the ground plane
  EXPECT_LT(l.translation.ratio, 1e-12);
  EXPECT_NEAR(l.translation_eigenvalues(2), 2000.0, 1e-6);  // the weight counts
  EXPECT_NEAR(std::abs(l.rotation.axis.z()), 1.0, 1e-9);   // the yaw
  EXPECT_LT(l.rotation.ratio, 1e-12);
}

TEST(PlaneInformation, AClosedRoomConstrainsEveryDirection) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-4.0, 4.0);
  PlaneInformation info;
  for (int i = 0; i < 100; ++i) {
    for (int axis = 0; axis < 3; ++axis) {
      for (const double side : {-4.0, 4.0}) {
        Eigen::Vector3d p(u(rng), u(rng), u(rng));
        p(axis) = side;
        info.Add(p, -Eigen::Vector3d::Unit(axis) * (side > 0 ? 1.0 : -1.0));
      }
    }
  }
  const Localizability l = info.Analyze();
  EXPECT_GT(l.translation.ratio, 0.8);
  EXPECT_GT(l.rotation.ratio, 0.5);
}

TEST(PlaneInformation, NoPointsIsNoInformation) {
  const Localizability l = PlaneInformation().Analyze();
  EXPECT_EQ(l.points, 0);
  EXPECT_EQ(l.translation.eigenvalue, 0.0);
  EXPECT_EQ(l.translation.ratio, 0.0);
  EXPECT_EQ(l.rotation.ratio, 0.0);
}

TEST(DegenerateTranslations, ATunnelHasOneAnOpenFieldTwoAClosedRoomNone) {
  std::mt19937 rng(5);
  const Eigen::MatrixXd tunnel = DegenerateTranslations(Tunnel(100, &rng).Analyze(), 0.02);
  ASSERT_EQ(tunnel.cols(), 1);
  EXPECT_NEAR(std::abs(tunnel(0, 0)), 1.0, 1e-9);
  PlaneInformation field, room;
  std::uniform_real_distribution<double> u(-10.0, 10.0);
  for (int i = 0; i < 200; ++i) field.Add(Eigen::Vector3d(u(rng), u(rng), -1.5), Eigen::Vector3d::UnitZ());
  const Eigen::MatrixXd ground = DegenerateTranslations(field.Analyze(), 0.02);
  ASSERT_EQ(ground.cols(), 2);
  EXPECT_NEAR(ground.col(0).z(), 0.0, 1e-9);
  EXPECT_NEAR(ground.col(1).z(), 0.0, 1e-9);
  for (int axis = 0; axis < 3; ++axis) room.Add(Eigen::Vector3d::Unit(axis), Eigen::Vector3d::Unit(axis));
  EXPECT_EQ(DegenerateTranslations(room.Analyze(), 0.02).cols(), 0);
  EXPECT_EQ(DegenerateTranslations(PlaneInformation().Analyze(), 0.02).cols(), 0);
}

TEST(RemoveAxes, AWallSlightlyOffTheAxisNoLongerSeesAlongItAndKeepsItsResidual) {
  const Eigen::Matrix<double, 3, Eigen::Dynamic> axis = Eigen::Vector3d::UnitX();
  // A tunnel wall y = 5 fitted 2 degrees off: its normal leans along the axis.
  Plane wall;
  wall.normal = Eigen::Vector3d(std::sin(0.035), -std::cos(0.035), 0.0);
  wall.d = 5.0;
  const Eigen::Vector3d p(3.0, 4.9, 1.0);  // a point 0.1 m off the wall
  const Plane out = RemoveAxes(wall, p, axis, 0.3);
  EXPECT_NEAR(out.normal.norm(), 1.0, 1e-12);
  EXPECT_NEAR(out.normal.x(), 0.0, 1e-12);
  // The residual keeps its value up to cos(2 deg); a move along the axis no longer changes it.
  const auto residual = [](const Plane& q, const Eigen::Vector3d& x) { return q.normal.dot(x) + q.d; };
  EXPECT_NEAR(residual(out, p), residual(wall, p) * std::cos(0.035), 1e-12);
  EXPECT_NEAR(residual(out, p + Eigen::Vector3d(0.5, 0, 0)), residual(out, p), 1e-12);
  EXPECT_GT(std::abs(residual(wall, p + Eigen::Vector3d(0.5, 0, 0)) - residual(wall, p)), 0.01);
}

TEST(RemoveAxes, APlaneFacingTheAxisAndNoAxesLeaveThePlaneAsItIs) {
  Plane cabinet;
  cabinet.normal = Eigen::Vector3d(-0.96, 0.28, 0.0);  // a face across the axis, seen at an angle
  cabinet.d = 12.0;
  const Eigen::Vector3d p(12.4, 1.0, 0.5);
  const Plane same = RemoveAxes(cabinet, p, Eigen::Matrix<double, 3, Eigen::Dynamic>(Eigen::Vector3d::UnitX()), 0.3);
  EXPECT_EQ(same.normal, cabinet.normal);
  EXPECT_EQ(same.d, cabinet.d);
  const Plane none = RemoveAxes(cabinet, p, Eigen::Matrix<double, 3, Eigen::Dynamic>(3, 0), 0.3);
  EXPECT_EQ(none.normal, cabinet.normal);
  EXPECT_EQ(none.d, cabinet.d);
}

}  // namespace
}  // namespace clic::lidar
