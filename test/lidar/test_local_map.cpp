#include "clic/lidar/local_map.h"

#include <gtest/gtest.h>

#include <random>

#include "support/numeric.h"

namespace clic::lidar {
namespace {

/// Points on the plane n^T x + d = 0 around `center`, spaced ~0.2 m, with noise.
std::vector<Eigen::Vector3d> PlanePoints(const Eigen::Vector3d& n, double d, const Eigen::Vector3d& center, double half,
                                         double noise, std::mt19937& rng) {
  const Eigen::Vector3d a = n.unitOrthogonal(), b = n.cross(a);
  const Eigen::Vector3d c = center - (n.dot(center) + d) * n;
  std::normal_distribution<double> g(0.0, noise);
  std::vector<Eigen::Vector3d> out;
  for (double x = -half; x <= half; x += 0.2) {
    for (double y = -half; y <= half; y += 0.2) out.push_back(c + x * a + y * b + g(rng) * n);
  }
  return out;
}

TEST(LocalMap, FindsTheLocalPlaneOfThePoints) {
  std::mt19937 rng(141);
  LocalMap map;
  const Eigen::Vector3d n = Eigen::Vector3d(0.2, -0.3, 1.0).normalized();
  map.AddKeyscan(0, Eigen::Isometry3d::Identity(), PlanePoints(n, -2.0, Eigen::Vector3d(5, 5, 0), 4.0, 0.005, rng));
  ASSERT_GT(map.NumPoints(), 500u);
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector3d q = Eigen::Vector3d(5, 5, 0) + test::RandomVector(rng, 1.5);
    const Eigen::Vector3d on = q - (n.dot(q) - 2.0) * n;  // the query projected on the plane
    const auto plane = map.FindPlane(on + 0.05 * n);       // 5 cm off the plane
    ASSERT_TRUE(plane);
    // Five neighbours 0.2 m apart with 5 mm noise: the normal is good to a few degrees, and the
    // fitted plane passes through the true one where the query is.
    EXPECT_GT(std::abs(plane->normal.dot(n)), 0.995);
    EXPECT_LT(std::abs(plane->normal.dot(on) + plane->d), 0.01);
    EXPECT_NEAR(std::abs(plane->normal.dot(on + 0.05 * n) + plane->d), 0.05, 0.01);
  }
}

TEST(LocalMap, RejectsScatteredFarAndMissingNeighbours) {
  std::mt19937 rng(142);
  LocalMap map;
  // A wall at x = 0, and a cloud of scattered points (foliage) around (5, 5, 5).
  auto points = PlanePoints(Eigen::Vector3d::UnitX(), 0.0, Eigen::Vector3d(0, 2, 2), 2.0, 0.0, rng);
  std::uniform_real_distribution<double> u(-0.6, 0.6);
  for (int i = 0; i < 300; ++i) points.emplace_back(5 + u(rng), 5 + u(rng), 5 + u(rng));
  map.AddKeyscan(0, Eigen::Isometry3d::Identity(), points);
  EXPECT_TRUE(map.FindPlane(Eigen::Vector3d(0.0, 2.0, 2.0)));    // on the wall
  EXPECT_TRUE(map.FindPlane(Eigen::Vector3d(0.5, 2.0, 2.0)));    // 0.5 m in front of it
  EXPECT_FALSE(map.FindPlane(Eigen::Vector3d(1.2, 2.0, 2.0)));   // neighbours > 1 m away
  EXPECT_FALSE(map.FindPlane(Eigen::Vector3d(5.0, 5.0, 5.0)));   // scattered: not planar
  EXPECT_FALSE(map.FindPlane(Eigen::Vector3d(10, -10, 10)));     // nothing there
}

TEST(LocalMap, KeyscansPruningAndDensityAreBounded) {
  std::mt19937 rng(143);
  LocalMapOptions o;
  o.radius = 20.0;
  LocalMap map(o);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  EXPECT_TRUE(map.IsKeyscan(0, T));
  map.AddKeyscan(0, T, PlanePoints(Eigen::Vector3d::UnitZ(), 0.0, Eigen::Vector3d::Zero(), 3.0, 0.0, rng));
  const size_t once = map.NumPoints();
  map.AddKeyscan(0, T, PlanePoints(Eigen::Vector3d::UnitZ(), 0.0, Eigen::Vector3d::Zero(), 3.0, 0.0, rng));
  EXPECT_EQ(map.NumPoints(), once);  // the same points again: min_spacing keeps them out
  EXPECT_FALSE(map.IsKeyscan(100000000, T));  // no motion, 0.1 s
  EXPECT_TRUE(map.IsKeyscan(100000000, T, 1));  // but a second LiDAR has its own history
  T.translation().x() = 0.5;
  EXPECT_TRUE(map.IsKeyscan(100000000, T));  // moved 0.5 m > 0.3 m
  // Standing still: never by time alone by default; after keyscan_time when it is set.
  EXPECT_FALSE(map.IsKeyscan(2000000000, Eigen::Isometry3d::Identity()));
  LocalMapOptions timed = o;
  timed.keyscan_time = 1.0;
  LocalMap timed_map(timed);
  timed_map.AddKeyscan(0, Eigen::Isometry3d::Identity(), {Eigen::Vector3d::Zero()});
  EXPECT_FALSE(timed_map.IsKeyscan(500000000, Eigen::Isometry3d::Identity()));
  EXPECT_TRUE(timed_map.IsKeyscan(2000000000, Eigen::Isometry3d::Identity()));  // 2 s later
  map.Prune(Eigen::Vector3d(100, 0, 0));
  EXPECT_EQ(map.NumPoints(), 0u);
  EXPECT_TRUE(map.Empty());
}

}  // namespace
}  // namespace clic::lidar
