// The simulator's real-world features: uneven ground, vegetation as volumes of leaves, and
// objects that move while the LiDAR sweeps them.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "clic/common/time.h"
#include "clic/sim/simulator.h"

namespace clic::sim {
namespace {

Ray RayFrom(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double time = 0.0) {
  Ray r;
  r.origin = o;
  r.dir = d.normalized();
  r.time = time;
  return r;
}

TEST(Terrain, RaysStopAtTheFirstCrossingOfTheGround) {
  const Terrain ground = Terrain::Random(0.3, 4.0, 30.0, 7);
  ASSERT_FALSE(ground.Flat());
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int hits = 0;
  for (int i = 0; i < 2000; ++i) {
    // Down from 1-3 m, as steep as 60 degrees and as flat as grazing.
    const Eigen::Vector3d o(20.0 * u(rng), 20.0 * u(rng), 2.0 + u(rng));
    const double el = -0.005 - 0.5 * (u(rng) + 1.0), az = M_PI * u(rng);
    const Ray ray = RayFrom(o, Eigen::Vector3d(std::cos(az) * std::cos(el), std::sin(az) * std::cos(el), std::sin(el)));
    SurfaceHit hit;
    if (!ground.Intersect(ray, 1e-3, 200.0, &hit)) continue;
    ++hits;
    const Eigen::Vector3d p = ray.origin + hit.t * ray.dir;
    ASSERT_NEAR(p.z(), ground.Height(p.head<2>()), 1e-9);
    // No earlier crossing: the ray is above the ground all the way there.
    for (double s = 0.0; s < hit.t - 1e-6; s += 0.01) {
      const Eigen::Vector3d q = ray.origin + s * ray.dir;
      ASSERT_GT(q.z(), ground.Height(q.head<2>()) - 1e-9) << "ray " << i << " crossed at " << s << " before " << hit.t;
    }
    EXPECT_NEAR(hit.normal.dot(ground.Normal(p.head<2>())), 1.0, 1e-12);
  }
  EXPECT_GT(hits, 1500);
  // The bounds hold and the normal is the gradient's.
  for (int i = 0; i < 1000; ++i) {
    const Eigen::Vector2d xy(50.0 * u(rng), 50.0 * u(rng));
    EXPECT_LE(std::abs(ground.Height(xy)), ground.MaxHeight());
    EXPECT_LE(ground.Gradient(xy).norm(), ground.MaxSlope());
    const double e = 1e-6;
    const Eigen::Vector2d numeric((ground.Height(xy + Eigen::Vector2d(e, 0)) - ground.Height(xy - Eigen::Vector2d(e, 0))) / (2 * e),
                                  (ground.Height(xy + Eigen::Vector2d(0, e)) - ground.Height(xy - Eigen::Vector2d(0, e))) / (2 * e));
    EXPECT_LT((numeric - ground.Gradient(xy)).norm(), 1e-7);
  }
  EXPECT_LE(ground.MaxHeight(), 0.3 + 1e-12);
}

TEST(Terrain, SolidsStandingOnTheGroundReachDownToItsLowestPoint) {
  Scene s;
  const int m = s.AddMaterial(Material());
  s.SetGround(m);
  Primitive box;
  box.center = Eigen::Vector3d(0, 0, 1);
  box.half = Eigen::Vector3d(1, 1, 1);
  box.material = m;
  Primitive floating = box;
  floating.center = Eigen::Vector3d(5, 0, 3);
  s.Add(box);
  s.Add(floating);
  s.Build();
  s.SetTerrain(Terrain::Random(0.2, 8.0, 40.0, 1));
  EXPECT_NEAR(s.Primitives()[0].Bounds().min.z(), -s.GetTerrain().MaxHeight(), 1e-12);
  EXPECT_NEAR(s.Primitives()[0].Bounds().max.z(), 2.0, 1e-12);
  EXPECT_NEAR(s.Primitives()[1].Bounds().min.z(), 2.0, 1e-12);  // not standing: unchanged
}

TEST(Vegetation, RaysGoAnExponentialDepthIntoACrownAndRepeat) {
  Primitive crown;
  crown.shape = Shape::kSphere;
  crown.center = Eigen::Vector3d(10, 0, 0);
  crown.radius = 4.0;
  crown.scatter_density = 2.0;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double depth_sum = 0.0, off_surface = 0.0;
  int hits = 0, through = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const Ray ray = RayFrom(Eigen::Vector3d::Zero(), Eigen::Vector3d(10.0, 0.3 * u(rng), 0.3 * u(rng)));
    SurfaceHit hit, again;
    if (!crown.Intersect(ray, 1e-3, 100.0, &hit)) {
      ++through;
      continue;
    }
    ASSERT_TRUE(crown.Intersect(ray, 1e-3, 100.0, &again));
    ASSERT_EQ(hit.t, again.t);  // the same ray stops at the same leaf
    const Eigen::Vector3d p = ray.origin + hit.t * ray.dir;
    ASSERT_LE(crown.SignedDistance(p), 1e-9);
    // Entry of the ray into the sphere.
    const double b = ray.origin.dot(ray.dir) - crown.center.dot(ray.dir);
    const double entry = -b - std::sqrt(b * b - ((ray.origin - crown.center).squaredNorm() - crown.radius * crown.radius));
    depth_sum += hit.t - entry;
    off_surface += hit.t - entry > 0.1;
    ++hits;
  }
  // Chords are about 8 m long: P(through) = exp(-16), so every ray stops; mean depth 1 / density.
  EXPECT_EQ(through, 0);
  EXPECT_NEAR(depth_sum / hits, 0.5, 0.02);
  EXPECT_NEAR(off_surface / hits, std::exp(-0.2), 0.02);
}

TEST(Movers, EachRaySeesThemWhereTheyAreAtItsTime) {
  Scene s;
  const int m = s.AddMaterial(Material());
  s.SetGround(m);
  Mover car;
  car.body.shape = Shape::kBox;
  car.body.half = Eigen::Vector3d(2.0, 1.0, 0.7);
  car.body.center = Eigen::Vector3d(0, 0, 0.8);
  car.body.material = m;
  car.path = {Eigen::Vector2d(0, 10), Eigen::Vector2d(40, 10)};
  car.speed = 5.0;
  s.AddMover(car);
  s.Build();
  // At t the car's centre is at x = 5 t for t <= 8, then it drives back.
  for (double t : {1.0, 3.0, 7.0, 9.0, 12.0}) {
    const double x = t <= 8.0 ? 5.0 * t : 80.0 - 5.0 * t;
    const Primitive at = s.Movers()[0].At(t, s.GetTerrain());
    EXPECT_NEAR(at.center.x(), x, 1e-9);
    EXPECT_NEAR(std::abs(at.rotation(0, 0)), 1.0, 1e-12);
    SurfaceHit hit;
    // A ray towards the car's centre at time t hits it 1 m before the centre (its side)...
    ASSERT_TRUE(s.Intersect(RayFrom(Eigen::Vector3d(x, 0, 0.8), Eigen::Vector3d(0, 1, 0), t), 1e-3, 100.0, &hit));
    EXPECT_NEAR(hit.t, 9.0, 1e-9);
    EXPECT_EQ(hit.label, HitLabel::kMoving);
    EXPECT_EQ(hit.primitive, static_cast<int>(s.NumPrimitives()));
    // ... and a second later it has gone: the ray reaches the ground behind or nothing.
    SurfaceHit later;
    const bool found = s.Intersect(RayFrom(Eigen::Vector3d(x, 0, 0.8), Eigen::Vector3d(0, 1, 0), t + 1.0), 1e-3, 100.0, &later);
    EXPECT_TRUE(!found || later.label != HitLabel::kMoving);
  }
}

SimulatorOptions Campus(double duration) {
  SimulatorOptions o;
  o.layout = "lvi";
  o.scene = ScenePreset::kCampus;
  o.motion.kind = MotionKind::kVehicle;
  o.motion.duration_s = duration;
  o.camera = false;
  o.noise = false;
  o.seed = 2;
  return o;
}

TEST(Simulator, VehiclesFollowTheUnevenGroundAndWalkersStayUpright) {
  for (const MotionKind kind : {MotionKind::kVehicle, MotionKind::kHandheld}) {
    SimulatorOptions flat_o = Campus(8.0), uneven_o = Campus(8.0);
    flat_o.motion.kind = uneven_o.motion.kind = kind;
    uneven_o.imperfections.terrain_amplitude = 0.3;
    Simulator flat, uneven;
    std::string error;
    ASSERT_TRUE(flat.Init(flat_o, &error)) << error;
    ASSERT_TRUE(uneven.Init(uneven_o, &error)) << error;
    const Terrain& ground = uneven.GetScene().GetTerrain();
    ASSERT_FALSE(ground.Flat());
    double worst_tilt = 0.0, max_lift = 0.0;
    for (int64_t t = SecToNs(3.0); t < SecToNs(7.0); t += SecToNs(0.1)) {
      const spline::Pose a = *flat.GroundTruth().PoseAt(t), b = *uneven.GroundTruth().PoseAt(t);
      // The platform point lies on the flat run's path lifted by the ground's height there (the
      // IMU sits off it, so compare the rotation and the height at the platform's x, y).
      const Eigen::Quaterniond tilt = b.q_w_b * a.q_w_b.conjugate();
      const Eigen::Vector3d up = tilt * Eigen::Vector3d::UnitZ();
      const Eigen::Vector3d n = ground.Normal(b.p_w_b.head<2>());
      if (kind == MotionKind::kVehicle) {
        worst_tilt = std::max(worst_tilt, std::acos(std::clamp(up.dot(n), -1.0, 1.0)));
      } else {
        EXPECT_LT(tilt.angularDistance(Eigen::Quaterniond::Identity()), 1e-6);
        EXPECT_NEAR(b.p_w_b.z() - a.p_w_b.z(), ground.Height(a.p_w_b.head<2>()), 1e-3);
      }
      max_lift = std::max(max_lift, std::abs(b.p_w_b.z() - a.p_w_b.z()));
    }
    // The vehicle's IMU is off the platform point, so its x, y differ a little from where the
    // normal was taken: a few mrad.
    if (kind == MotionKind::kVehicle) {
      EXPECT_LT(worst_tilt, 0.01);
    }
    EXPECT_GT(max_lift, 0.02);
  }
}

TEST(Simulator, ReturnsOfMoversAndLeavesAreLabelledAndMoversLieOnTheirBodiesAtTheReturnsTime) {
  SimulatorOptions o = Campus(6.0);
  o.imperfections.vegetation_density = 2.0;
  o.imperfections.cars = 4;
  o.imperfections.people = 6;
  Simulator sim;
  std::string error;
  ASSERT_TRUE(sim.Init(o, &error)) << error;
  ASSERT_EQ(sim.GetScene().Movers().size(), 10u);
  const Scene& scene = sim.GetScene();
  const auto scan = CastLidarScan(scene, sim.GroundTruth(), sim.Layout().lidars[0], 0, 50, SecToNs(5.0), 1, false, 2);
  EXPECT_TRUE(scan.labelled);
  int moving = 0, leaves = 0, total = 0;
  double worst_on_body = 0.0;
  int still_on_a_body_later = 0;
  for (const LidarPoint& pt : scan.points) {
    if (!pt.valid) continue;
    ++total;
    const spline::Pose pose = *sim.GroundTruth().PoseAt(pt.t_ns);
    const Eigen::Vector3d p_w = pose.p_w_b + pose.q_w_b * (sim.Layout().lidars[0].T_imu_lidar * pt.p.cast<double>());
    if (pt.label == HitLabel::kVegetation) ++leaves;
    if (pt.label != HitLabel::kMoving) continue;
    ++moving;
    double d = 1e9, d_other = 1e9;
    for (const Mover& m : scene.Movers()) {
      d = std::min(d, std::abs(m.At(NsToSec(pt.t_ns), scene.GetTerrain()).SignedDistance(p_w)));
      d_other = std::min(d_other, std::abs(m.At(NsToSec(pt.t_ns) + 0.5, scene.GetTerrain()).SignedDistance(p_w)));
    }
    worst_on_body = std::max(worst_on_body, d);
    still_on_a_body_later += d_other < 0.01;
  }
  EXPECT_GT(moving, 100);
  EXPECT_GT(leaves, 100);
  EXPECT_LT(worst_on_body, 1e-4);
  RecordProperty("moving_share", ::testing::PrintToString(static_cast<double>(moving) / total));
  // Half a second later the movers are elsewhere: few of those returns are on a body then (a
  // car's flat side sliding along itself keeps some).
  EXPECT_LT(still_on_a_body_later, 0.3 * moving);
  // Without the imperfections the scene has no labels and the cloud layout is the dataset's.
  Simulator plain;
  ASSERT_TRUE(plain.Init(Campus(6.0), &error)) << error;
  EXPECT_FALSE(plain.GetScene().HasLabels());
}

}  // namespace
}  // namespace clic::sim
