// Moving objects (map.dynamic), in memory (simulator -> core): a campus drive with cars and
// pedestrians beside the route; what the keyscans hand to the saved map, and the local map, with
// and without the free-space check. Points are judged against the simulated world: on a static
// surface, or where a mover went.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "clic/common/config.h"
#include "clic/estimator/estimator.h"
#include "clic/estimator/options_io.h"
#include "clic/lidar/global_map.h"
#include "clic/sim/simulator.h"
#include "support/sim_feeder.h"

namespace clic {
namespace {

struct Outcome {
  double saved_share = 0.0;  ///< of the saved map (as map.pcd, of the first 11.5 s), where movers went
  double local_share = 0.0;  ///< of the final local map's
  size_t saved_points = 0;
  double ape = 0.0;
  estimator::Timing timing;
};

Outcome Drive(bool remove_dynamic) {
  sim::SimulatorOptions o;
  o.layout = "lvi";
  o.scene = sim::ScenePreset::kCampus;
  o.motion.kind = sim::MotionKind::kVehicle;
  o.motion.duration_s = 16.0;
  o.camera = false;
  o.seed = 4;
  o.imperfections.cars = 4;
  o.imperfections.people = 6;
  sim::Simulator sim;
  std::string error;
  EXPECT_TRUE(sim.Init(o, &error)) << error;
  Config cfg = Config::FromFile(std::string(CLIC_SOURCE_DIR) + "/config/lvi/clio.yaml");
  if (!remove_dynamic) cfg.ApplyOverrides({"map.dynamic.views=0"});
  estimator::Estimator est(estimator::LoadEstimatorOptions(cfg), Logger(nullptr, LogLevel::kWarn));
  test::Feeder feeder(&est, o.start_stamp_ns);
  std::vector<Eigen::Vector3d> saved;
  struct Taker : sim::SimSink {  // the feeder, taking the keyscans for the saved map as they come
    test::Feeder* f;
    estimator::Estimator* e;
    std::vector<Eigen::Vector3d>* out;
    int64_t cutoff_ns;
    void Take() {
      for (const auto& k : e->TakeNewKeyscans()) {
        if (k.t_ns < cutoff_ns) out->insert(out->end(), k.points_w.begin(), k.points_w.end());
      }
    }
    void Imu(const sim::ImuSample& s, int64_t a, int64_t b) override { f->Imu(s, a, b); }
    void Lidar(const sim::LidarScan& s, int64_t a, int64_t b) override { f->Lidar(s, a, b); Take(); }
    void Image(const sim::ImageFrame&, int64_t, int64_t) override {}
    void Prism(const Eigen::Vector3d&, int64_t, int64_t) override {}
  } taker;
  taker.f = &feeder;
  taker.e = &est;
  taker.out = &saved;
  // The keyscans of the first 11.5 s: judged by every later view (4 s of them) in either run.
  taker.cutoff_ns = o.start_stamp_ns + SecToNs(11.5);
  sim.Run(&taker);
  taker.Take();
  for (const auto& p : est.TakeRemainingPoses()) feeder.poses.push_back(p);
  Outcome r;
  r.timing = est.Timings();
  EXPECT_GT(feeder.poses.size(), 100u);
  // The estimator's world in the simulator's, from the first pose.
  const auto g0 = sim.GroundTruth().PoseAt(feeder.poses.front().t_ns - o.start_stamp_ns);
  const Eigen::Quaterniond q = g0->q_w_b * feeder.poses.front().q_w_b.conjugate();
  const Eigen::Vector3d t = g0->p_w_b - q * feeder.poses.front().p_w_b;
  const sim::Scene& scene = sim.GetScene();
  const auto share = [&](const std::vector<Eigen::Vector3d>& points) {
    size_t moving = 0;
    for (const Eigen::Vector3d& p_est : points) {
      const Eigen::Vector3d p = q * p_est + t;
      if (scene.DistanceToSurface(p) <= 0.15) continue;
      for (const sim::Mover& m : scene.Movers()) {
        if (m.Sweeps(p, scene.GetTerrain(), 0.25)) {
          ++moving;
          break;
        }
      }
    }
    return static_cast<double>(moving) / std::max<size_t>(1, points.size());
  };
  lidar::GlobalMap grid(0.2, 10000000);  // as map.pcd: a point per 0.2 m voxel
  grid.Add(saved);
  std::vector<Eigen::Vector3d> voxels;
  for (const Eigen::Vector3f& p : grid.Points()) voxels.push_back(p.cast<double>());
  r.saved_points = voxels.size();
  r.saved_share = share(voxels);
  std::vector<Eigen::Vector3d> local;
  for (const Eigen::Vector3f& p : est.Map().Points()) local.push_back(p.cast<double>());
  r.local_share = share(local);
  r.ape = test::Ape(feeder.poses, sim.GroundTruth(), o.start_stamp_ns);
  return r;
}

TEST(MovingObjects, CarsAndPedestriansStayOutOfTheMaps) {
  const Outcome off = Drive(false), on = Drive(true);
  RecordProperty("saved_share_off", ::testing::PrintToString(off.saved_share));
  RecordProperty("saved_share_on", ::testing::PrintToString(on.saved_share));
  RecordProperty("local_share_off", ::testing::PrintToString(off.local_share));
  RecordProperty("local_share_on", ::testing::PrintToString(on.local_share));
  RecordProperty("ape_off", ::testing::PrintToString(off.ape));
  RecordProperty("ape_on", ::testing::PrintToString(on.ape));
  RecordProperty("saved_points_off", ::testing::PrintToString(off.saved_points));
  RecordProperty("saved_points_on", ::testing::PrintToString(on.saved_points));
  // Without the check the movers' trails are in both maps. This drive is short (35 m) for its ten
  // movers, which go back and forth along it: 11 % of the saved map is where they went. The check
  // keeps out about two thirds of that (measured 11.4 -> 4.0 %, the local map 8.3 -> 2.6 %; on the
  // 60 s drive, map.pcd 3.2 -> 0.85 %). On that drive 60 % of what stays is above the sensor's
  // height, where the rays past it went to the sky and returned nothing to judge it by. (Before
  // map.dynamic.elevation_error allowed for the lasers' elevation errors: 3.1 and 2.0 % here, and
  // the ground of miscalibrated lasers was taken for free space.)
  EXPECT_GT(off.saved_share, 0.05);
  EXPECT_LT(on.saved_share, 0.4 * off.saved_share);
  EXPECT_LT(on.local_share, 0.4 * off.local_share);
  // Static structure stays: the saved map loses little beyond the movers' points.
  EXPECT_GT(static_cast<double>(on.saved_points), (1.0 - off.saved_share - 0.03) * static_cast<double>(off.saved_points));
  EXPECT_GT(on.timing.dynamic_held_back + on.timing.dynamic_removed, 0);
  EXPECT_EQ(off.timing.dynamic_held_back + off.timing.dynamic_removed + off.timing.dynamic_window_points, 0);
  EXPECT_LT(on.ape, 1.2 * off.ape + 0.002);
}

}  // namespace
}  // namespace clic
