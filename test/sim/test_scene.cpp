#include "clic/sim/scene.h"

#include <gtest/gtest.h>

#include <random>

#include "clic/sim/motion.h"

#include "support/numeric.h"

namespace clic::sim {
namespace {

Scene PresetScene(ScenePreset preset) {
  SceneOptions o;
  o.preset = preset;
  o.seed = 3;
  for (int i = 0; i < 200; ++i) {
    const double a = i * 2.0 * M_PI / 200.0;
    o.path.emplace_back(15.0 * std::cos(a), 9.0 * std::sin(a), 1.5);
  }
  std::string error;
  Scene s = BuildScene(o, &error);
  EXPECT_TRUE(error.empty()) << error;
  return s;
}

Ray RandomRay(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Ray r;
  r.origin = Eigen::Vector3d(20.0 * u(rng), 12.0 * u(rng), 0.5 + 3.0 * (u(rng) + 1.0));
  r.dir = test::RandomVector(rng).normalized();
  return r;
}

/// Nearest hit by testing every primitive (the reference for the BVH).
bool BruteForce(const Scene& s, const Ray& ray, double t_max, SurfaceHit* hit) {
  bool found = s.HasGround() && IntersectGround(ray, 1e-3, t_max, hit);
  double best = found ? hit->t : t_max;
  for (int i = 0; i < static_cast<int>(s.NumPrimitives()); ++i) {
    SurfaceHit h;
    if (s.Primitives()[i].Intersect(ray, 1e-3, best, &h)) {
      h.primitive = i;
      *hit = h;
      best = h.t;
      found = true;
    }
  }
  return found;
}

TEST(Primitive, HitsLieOnTheSurfaceWithUnitNormalsFacingTheRay) {
  std::mt19937 rng(71);
  Primitive box;
  box.shape = Shape::kBox;
  box.center = Eigen::Vector3d(1, 2, 3);
  box.half = Eigen::Vector3d(0.5, 1.0, 2.0);
  box.rotation = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  Primitive cyl;
  cyl.shape = Shape::kCylinder;
  cyl.center = Eigen::Vector3d(-1, 0, 2);
  cyl.radius = 0.8;
  cyl.half_height = 1.5;
  Primitive sph;
  sph.shape = Shape::kSphere;
  sph.center = Eigen::Vector3d(0, -2, 1);
  sph.radius = 1.2;
  int hits = 0;
  for (const Primitive& p : {box, cyl, sph}) {
    for (int i = 0; i < 2000; ++i) {
      Ray ray;
      ray.origin = p.center + test::RandomVector(rng, 4.0);
      if (p.SignedDistance(ray.origin) < 0.0) continue;  // from inside, the exit face is hit
      ray.dir = (p.center + test::RandomVector(rng, 0.8) - ray.origin).normalized();
      SurfaceHit h;
      if (!p.Intersect(ray, 1e-6, 1e9, &h)) continue;
      ++hits;
      const Eigen::Vector3d x = ray.origin + h.t * ray.dir;
      EXPECT_LT(std::abs(p.SignedDistance(x)), 1e-9);
      EXPECT_NEAR(h.normal.norm(), 1.0, 1e-12);
      EXPECT_LE(h.normal.dot(ray.dir), 1e-12);
      // Nothing of the solid lies on the ray before the hit.
      EXPECT_GT(p.SignedDistance(ray.origin + 0.5 * h.t * ray.dir), -1e-9);
    }
  }
  EXPECT_GT(hits, 3000);
}

TEST(Scene, BvhAndCandidateListsAgreeWithBruteForce) {
  for (ScenePreset preset : {ScenePreset::kHall, ScenePreset::kCampus, ScenePreset::kOpenField}) {
    const Scene s = PresetScene(preset);
    ASSERT_GT(s.NumPrimitives(), 10u);
    std::mt19937 rng(72);
    std::vector<int> all(s.NumPrimitives());
    std::vector<double> zeros(s.NumPrimitives(), 0.0);
    for (size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
    int hint = -2;
    for (int i = 0; i < 3000; ++i) {
      const Ray ray = RandomRay(rng);
      SurfaceHit a, b, c;
      const bool fa = BruteForce(s, ray, 500.0, &a);
      const bool fb = s.Intersect(ray, 1e-3, 500.0, &b, &hint);
      const bool fc = s.IntersectCandidates(ray, 1e-3, 500.0, all, zeros, &c);
      ASSERT_EQ(fa, fb);
      ASSERT_EQ(fa, fc);
      if (!fa) continue;
      EXPECT_NEAR(a.t, b.t, 1e-9);
      EXPECT_NEAR(a.t, c.t, 1e-9);
      // Touching solids may tie; the point must lie on the solid the BVH reports.
      const Eigen::Vector3d x = ray.origin + b.t * ray.dir;
      const double on = b.primitive < 0 ? std::abs(x.z()) : std::abs(s.Primitives()[b.primitive].SignedDistance(x));
      EXPECT_LT(on, 1e-9);
    }
  }
}

TEST(Scene, SolidsKeepClearOfThePath) {
  const Scene s = PresetScene(ScenePreset::kCampus);
  for (int i = 0; i < 200; ++i) {
    const double a = i * 2.0 * M_PI / 200.0;
    const Eigen::Vector3d q(15.0 * std::cos(a), 9.0 * std::sin(a), 1.5);
    for (const Primitive& p : s.Primitives()) EXPECT_GE(p.SignedDistance(q), 2.0 - 1e-9);
  }
}

TEST(Scene, OpenFieldHasOnlyGroundWithinTheLidarRange) {
  SceneOptions o;
  o.preset = ScenePreset::kOpenField;
  o.open_field_min_distance = 110.0;
  for (int i = 0; i < 50; ++i) o.path.emplace_back(i * 1.0, 0.0, 1.4);
  std::string error;
  const Scene s = BuildScene(o, &error);
  ASSERT_GT(s.NumPrimitives(), 20u);
  for (const Primitive& p : s.Primitives()) {
    for (const Eigen::Vector3d& q : o.path) EXPECT_GT((p.center - q).head<2>().norm(), 110.0);
  }
}

TEST(Scene, TheTunnelEnclosesTheStraightDriveAndOnlyItsCabinetsFaceAlongIt) {
  MotionOptions motion;
  motion.kind = MotionKind::kStraight;
  motion.duration_s = 20.0;
  std::string error;
  const auto poses = GeneratePlatformMotion(motion, 10.0, &error);
  ASSERT_FALSE(poses.empty()) << error;
  // 5 m/s along +x after the 2 s standing and the 2 s ramp: 5 * (20 - 2 - 1) = 85 m, weaving < 0.8 m.
  EXPECT_NEAR(poses.back().p_w_b.x(), 85.0, 0.5);
  for (const auto& p : poses) EXPECT_LT(std::abs(p.p_w_b.y()), 0.8);
  SceneOptions o;
  o.preset = ScenePreset::kTunnel;
  for (const auto& p : poses) o.path.push_back(p.p_w_b);
  const Scene s = BuildScene(o, &error);
  ASSERT_GE(s.NumPrimitives(), 3u + 10u);  // two walls, the ceiling, a cabinet every 30-45 m of 485 m
  // Rays from the path: up hits the ceiling at 6 m, sideways a wall (or a cabinet) 4.5-5.8 m away,
  // along the axis nothing within 150 m unless a cabinet's face.
  for (size_t i = 0; i < o.path.size(); i += 20) {
    const Eigen::Vector3d q = o.path[i];
    SurfaceHit hit;
    ASSERT_TRUE(s.Intersect(Ray{q, Eigen::Vector3d::UnitZ()}, 0.0, 100.0, &hit));
    EXPECT_NEAR(q.z() + hit.t, 6.0, 1e-9);
    for (const double side : {1.0, -1.0}) {
      ASSERT_TRUE(s.Intersect(Ray{q, side * Eigen::Vector3d::UnitY()}, 0.0, 100.0, &hit));
      EXPECT_GT(hit.t, 4.0);
      EXPECT_LT(hit.t, 5.9);
    }
    for (const double side : {1.0, -1.0}) {
      if (s.Intersect(Ray{q, side * Eigen::Vector3d::UnitX()}, 0.0, 150.0, &hit)) {
        EXPECT_NE(hit.primitive, -1);
        EXPECT_GE(hit.primitive, 3);  // a cabinet, not a wall or the ceiling
        EXPECT_NEAR(std::abs(hit.normal.x()), 1.0, 1e-9);
      }
    }
  }
}

double MinY(const std::vector<Eigen::Vector3d>& path) {
  double y = 1e9;
  for (const auto& q : path) y = std::min(y, q.y());
  return y;
}
double MaxY(const std::vector<Eigen::Vector3d>& path) {
  double y = -1e9;
  for (const auto& q : path) y = std::max(y, q.y());
  return y;
}

TEST(Scene, TheCorridorEnclosesTheDroneFlightAndOnlyPillarsAndDoorFramesFaceAlongIt) {
  MotionOptions motion;
  motion.kind = MotionKind::kDroneStraight;
  motion.duration_s = 30.0;
  std::string error;
  const auto poses = GeneratePlatformMotion(motion, 10.0, &error);
  ASSERT_FALSE(poses.empty()) << error;
  // 1.5 m/s along +x after the 2 s standing and the 2 s ramp: 1.5 * (30 - 2 - 1) = 40.5 m,
  // weaving at most 2 * 1.2 m sideways, 1.3-1.9 m high; a multirotor leans into its acceleration.
  EXPECT_NEAR(poses.back().p_w_b.x(), 40.5, 0.1);
  for (const auto& p : poses) {
    EXPECT_LT(std::abs(p.p_w_b.y()), 2.41);
    EXPECT_GT(p.p_w_b.z(), 1.29);
    EXPECT_LT(p.p_w_b.z(), 1.91);
    EXPECT_GT((p.q_w_b * Eigen::Vector3d::UnitZ()).z(), std::cos(0.2));
  }
  SceneOptions o;
  o.preset = ScenePreset::kCorridor;
  for (const auto& p : poses) o.path.push_back(p.p_w_b);
  const Scene s = BuildScene(o, &error);
  const double yc = 0.5 * (MinY(o.path) + MaxY(o.path));  // the corridor's centre line
  ASSERT_GE(s.NumPrimitives(), 3u + 15u);  // walls, ceiling, a pillar every 12-20 m of 340 m
  // Up: the ceiling at 3.5 m; sideways: a wall (or a pillar, a jamb) 1.2-5.3 m away; along the
  // axis nothing within 140 m but the face of a pillar or a jamb.
  for (size_t i = 0; i < o.path.size(); i += 10) {
    const Eigen::Vector3d q = o.path[i];
    SurfaceHit hit;
    ASSERT_TRUE(s.Intersect(Ray{q, Eigen::Vector3d::UnitZ()}, 0.0, 100.0, &hit));
    EXPECT_NEAR(q.z() + hit.t, 3.5, 1e-9);
    for (const double side : {1.0, -1.0}) {
      ASSERT_TRUE(s.Intersect(Ray{q, side * Eigen::Vector3d::UnitY()}, 0.0, 100.0, &hit));
      EXPECT_GT(hit.t, 1.2);
      EXPECT_LT(std::abs(q.y() - yc + side * hit.t), 4.0 + 1e-9);
    }
    for (const double side : {1.0, -1.0}) {
      if (s.Intersect(Ray{q, side * Eigen::Vector3d::UnitX()}, 0.0, 140.0, &hit)) {
        EXPECT_GE(hit.primitive, 3);  // not a wall, the ceiling or the floor
        EXPECT_NEAR(std::abs(hit.normal.x()), 1.0, 1e-9);
      }
    }
  }
}

TEST(Scene, TheHighwayIsOpenRoadBetweenGuardRails) {
  MotionOptions motion;
  motion.kind = MotionKind::kStraight;
  motion.speed = 20.0;
  motion.duration_s = 20.0;
  std::string error;
  const auto poses = GeneratePlatformMotion(motion, 10.0, &error);
  ASSERT_FALSE(poses.empty()) << error;
  EXPECT_NEAR(poses.back().p_w_b.x(), 340.0, 1.0);  // 20 * (20 - 2 - 1)
  SceneOptions o;
  o.preset = ScenePreset::kHighway;
  for (const auto& p : poses) o.path.push_back(p.p_w_b);
  const Scene s = BuildScene(o, &error);
  const double yc = 0.5 * (MinY(o.path) + MaxY(o.path));  // the road's centre line
  ASSERT_GE(s.NumPrimitives(), 2u + 2u * 8u);  // two rails, a pair of poles every 40-60 m of 580 m
  int poles = 0;
  for (const Primitive& p : s.Primitives()) poles += p.shape == Shape::kCylinder && p.radius < 0.15;
  EXPECT_GE(poles, 16);
  EXPECT_LE(poles, 2 * 15);
  // Sideways at 0.55 m above the road: the rail 5.2-6.8 m away (the lane weaves 0.8 m at most,
  // the vehicle's path is its body's); nothing ahead within 100 m at that height but a pole.
  for (size_t i = 0; i < o.path.size(); i += 10) {
    const Eigen::Vector3d q(o.path[i].x(), o.path[i].y(), 0.55);
    SurfaceHit hit;
    for (const double side : {1.0, -1.0}) {
      ASSERT_TRUE(s.Intersect(Ray{q, side * Eigen::Vector3d::UnitY()}, 0.0, 100.0, &hit));
      EXPECT_NEAR(hit.t, 5.95 - side * (q.y() - yc), 1e-6);
    }
    ASSERT_FALSE(s.Intersect(Ray{q, Eigen::Vector3d::UnitX()}, 0.0, 100.0, &hit) && hit.primitive < 2);
  }
}

TEST(Scene, StreetsLineTheHairpinWithAWallBetweenTheLanes) {
  MotionOptions motion;
  motion.kind = MotionKind::kHairpin;
  motion.duration_s = 50.0;
  std::string error;
  const auto poses = GeneratePlatformMotion(motion, 10.0, &error);
  ASSERT_FALSE(poses.empty()) << error;
  SceneOptions o;
  o.preset = ScenePreset::kStreets;
  o.clearance = 2.5;
  for (const auto& p : poses) o.path.push_back(p.p_w_b);
  const Scene s = BuildScene(o, &error);
  // Lanes of 47.9 m: the wall, 2 x 5 buildings (x = -15 ... 49) and 2 x 10 poles (x = -15 ... 57),
  // none rejected by the clearance check.
  EXPECT_EQ(s.Summary(), "31 solids (11 boxes, 20 cylinders, 0 spheres) over a ground plane");
  for (const Eigen::Vector3d& q : o.path) {
    for (const Primitive& p : s.Primitives()) EXPECT_GE(p.SignedDistance(q), o.clearance);
  }
  // Looking right from either lane, the wall's face 5.85 m away; past the wall's end (8 m before
  // the U-turn) the view across both lanes is open.
  auto right_hit = [&](const Eigen::Vector3d& origin, double dir_y) {
    Ray ray;
    ray.origin = origin;
    ray.dir = Eigen::Vector3d(0.0, dir_y, 0.0);
    SurfaceHit hit;
    return s.Intersect(ray, 1e-3, 1e3, &hit) ? hit.t : 1e3;
  };
  double lane_end = 0.0;
  for (const auto& p : poses) {
    if (std::abs(p.p_w_b.y()) < 1e-9) lane_end = std::max(lane_end, p.p_w_b.x());
  }
  for (const double x : {3.0, 20.0, lane_end - 9.0}) {
    EXPECT_NEAR(right_hit(Eigen::Vector3d(x, 0.0, 0.8), -1.0), 5.85, 1e-9) << x;
    EXPECT_NEAR(right_hit(Eigen::Vector3d(x, -12.0, 0.8), 1.0), 5.85, 1e-9) << x;
  }
  EXPECT_GT(right_hit(Eigen::Vector3d(lane_end - 6.5, 0.0, 0.8), -1.0), 12.0);
}

TEST(Texture, BoxFilteredCellsAverageTheFinePattern) {
  // The albedo at a footprint equals (within the noise octaves) the mean of the fine pattern over it.
  Material m;
  m.noise_contrast = 0.0;
  m.cell_size = 0.5;
  std::mt19937 rng(73);
  std::uniform_real_distribution<double> u(-20.0, 20.0);
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector2d c(u(rng), u(rng));
    const double w = 0.3;  // footprint < cell
    double mean = 0.0;
    const int n = 60;
    for (int a = 0; a < n; ++a) {
      for (int b = 0; b < n; ++b) {
        mean += Albedo(m, c + Eigen::Vector2d((a + 0.5) / n - 0.5, (b + 0.5) / n - 0.5) * w, 0, 1e-6);
      }
    }
    mean /= n * n;
    EXPECT_NEAR(Albedo(m, c, 0, w), mean, 0.01);
  }
}

}  // namespace
}  // namespace clic::sim
