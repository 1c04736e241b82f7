// Free space of keyscan views (moving objects) and plane fits in vegetation, on simulated scans
// whose returns the simulator labels (static, vegetation, moving).
#include "clic/lidar/free_space.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "clic/common/time.h"
#include "clic/lidar/local_map.h"
#include "clic/sim/simulator.h"

namespace clic::lidar {
namespace {

/// A scan in the world (the truth's pose at each point's time), with the LiDAR's origin then.
struct WorldScan {
  std::vector<Eigen::Vector3d> points, origins;
  std::vector<sim::HitLabel> labels;
};

WorldScan Cast(const sim::Simulator& s, double t_s) {
  const sim::LidarSpec& spec = s.Layout().lidars[0];
  const sim::LidarScan scan = sim::CastLidarScan(s.GetScene(), s.GroundTruth(), spec, 0, std::llround(t_s * 10), SecToNs(t_s),
                                                 7, true, 2);
  WorldScan w;
  for (const sim::LidarPoint& pt : scan.points) {
    if (!pt.valid) continue;
    const spline::Pose pose = *s.GroundTruth().PoseAt(pt.t_ns);
    const Eigen::Isometry3d T_w_l = Eigen::Translation3d(pose.p_w_b) * pose.q_w_b * spec.T_imu_lidar;
    w.points.push_back(T_w_l * pt.p.cast<double>());
    w.origins.push_back(T_w_l.translation());
    w.labels.push_back(pt.label);
  }
  return w;
}

sim::Simulator Campus(double cars, double people, double vegetation, double beam_error_deg = 0.0) {
  sim::SimulatorOptions o;
  o.layout = "lvi";
  o.scene = sim::ScenePreset::kCampus;
  o.motion.kind = sim::MotionKind::kVehicle;
  o.motion.duration_s = 14.0;
  o.camera = false;
  o.seed = 3;
  o.imperfections.cars = cars;
  o.imperfections.people = people;
  o.imperfections.vegetation_density = vegetation;
  o.lidar_beam_error_deg = beam_error_deg;
  sim::Simulator s;
  std::string error;
  EXPECT_TRUE(s.Init(o, &error)) << error;
  return s;
}

/// Share of a scan's moving and static returns in the free space of views taken at `view_times`.
std::pair<double, double> FreeShares(const sim::Simulator& s, double scan_t, const std::vector<double>& view_times,
                                     FreeSpaceOptions o = {}) {
  o.views = static_cast<int>(view_times.size());
  o.view_interval = 0.0;
  FreeSpace space(o);
  for (double t : view_times) {
    const WorldScan v = Cast(s, t);
    space.Add(0, SecToNs(t), v.origins, v.points);
  }
  const WorldScan w = Cast(s, scan_t);
  int moving = 0, moving_free = 0, fixed = 0, fixed_free = 0;
  for (size_t i = 0; i < w.points.size(); ++i) {
    const bool free = space.Free(w.points[i]);
    if (w.labels[i] == sim::HitLabel::kMoving) {
      ++moving;
      moving_free += free;
    } else if (w.labels[i] == sim::HitLabel::kStatic) {
      ++fixed;
      fixed_free += free;
    }
  }
  EXPECT_GT(moving, 500);
  return {static_cast<double>(moving_free) / moving, static_cast<double>(fixed_free) / fixed};
}

TEST(FreeSpace, WhatLeftOrArrivedIsInTheViewsFreeSpaceAndStaticSurfacesAreNot) {
  const sim::Simulator s = Campus(4, 6, 0.0);
  // Departures: the returns at 6 s against eight views from 6.5 to 10 s.
  const auto [left, fixed_later] = FreeShares(s, 6.0, {6.5, 7.0, 7.5, 8.0, 8.5, 9.0, 9.5, 10.0});
  // Arrivals: the returns at 10 s against eight views from 6 to 9.5 s.
  const auto [arrived, fixed_earlier] = FreeShares(s, 10.0, {6.0, 6.5, 7.0, 7.5, 8.0, 8.5, 9.0, 9.5});
  RecordProperty("left", ::testing::PrintToString(left));
  RecordProperty("arrived", ::testing::PrintToString(arrived));
  RecordProperty("static", ::testing::PrintToString(std::max(fixed_later, fixed_earlier)));
  // Measured (seed 3, VLP-16 with 3 cm range noise): left 0.64, arrived 0.71; static 0.006, most
  // of them on thin poles and solid crowns (without map.dynamic.elevation_error's tolerance: left
  // 0.74, arrived 0.83, static 0.005 and 0.009). Judged by the nearest ray alone (not every
  // ray near the point) the static share was 0.032-0.036: the rays just outside an object's outline
  // as a later view sees it go on.
  EXPECT_GT(left, 0.6);
  EXPECT_GT(arrived, 0.6);
  EXPECT_LT(fixed_later, 0.02);
  EXPECT_LT(fixed_earlier, 0.02);
}

TEST(LocalMap, RefusesPlanesInAVegetationCrownButFitsTheSolidOne) {
  // The same campus with leaves and with solid crowns: a map of five scans, then the next scan's
  // crown returns look for a plane.
  double accepted[2];
  for (int leaves = 0; leaves < 2; ++leaves) {
    const sim::Simulator s = Campus(0, 0, leaves ? 2.0 : 0.0);
    LocalMap map;
    for (double t : {5.0, 5.5, 6.0, 6.5, 7.0}) map.AddKeyscan(SecToNs(t), Eigen::Isometry3d::Identity(), Cast(s, t).points);
    const WorldScan w = Cast(s, 7.5);
    int crown = 0, fitted = 0;
    for (size_t i = 0; i < w.points.size(); ++i) {
      // Crowns: spheres, leaves or not (with leaves every crown return is labelled vegetation).
      bool in_crown = false;
      for (const sim::Primitive& p : s.GetScene().Primitives()) {
        if (p.shape == sim::Shape::kSphere && p.SignedDistance(w.points[i]) < 0.1) in_crown = true;
      }
      if (!in_crown) continue;
      ++crown;
      fitted += map.FindPlane(w.points[i]).has_value();
    }
    ASSERT_GT(crown, 300);
    accepted[leaves] = static_cast<double>(fitted) / crown;
  }
  RecordProperty("solid", ::testing::PrintToString(accepted[0]));
  RecordProperty("leaves", ::testing::PrintToString(accepted[1]));
  // Measured: 0.49 of the solid crowns' returns fit a plane, 0.026 of the leaves' (0.22 without
  // map.check_neighbors: five scattered points are thin by chance).
  EXPECT_GT(accepted[0], 0.35);
  EXPECT_LT(accepted[1], 0.1);
}

/// The point `range` from the origin at this azimuth and elevation (degrees).
Eigen::Vector3d At(double az_deg, double el_deg, double range) {
  const double az = az_deg * M_PI / 180.0, el = el_deg * M_PI / 180.0;
  return range * Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
}

/// A view of rays from the origin, each `range` long, towards the given azimuths at elevation el.
RangeView Fan(const std::vector<double>& az_deg, double el_deg, double range) {
  std::vector<Eigen::Vector3d> points;
  for (const double a : az_deg) points.push_back(At(a, el_deg, range));
  return RangeView(std::vector<Eigen::Vector3d>(points.size(), Eigen::Vector3d::Zero()), points);
}

TEST(FreeSpace, AViewJudgesAPointByTheRaysBesideItAcrossTheBackAzimuthToo) {
  // Bins are half a degree; a ray judges the points within max_offset of its path, from its own
  // bin and the eight around it. Near 180 degrees of azimuth the bins beside wrap around.
  const FreeSpaceOptions o;
  const RangeView back = Fan({179.9}, 2.0, 30.0);
  EXPECT_TRUE(back.SawThrough(At(-179.95, 2.0, 10.0), o));   // across the wrap, 1.7 cm off the ray
  EXPECT_TRUE(back.SawThrough(At(179.9, 2.0, 10.0), o));     // on the ray, 20 m short of its return
  EXPECT_FALSE(back.SawThrough(At(179.9, 2.0, 29.9), o));    // where it returned: seen there
  EXPECT_FALSE(back.SawThrough(At(179.9, 2.0, 35.0), o));    // beyond it: hidden, not seen through
  EXPECT_FALSE(back.SawThrough(At(-179.0, 2.0, 10.0), o));   // 17 cm off the ray: no ray near
  EXPECT_FALSE(back.SawThrough(At(179.9, 3.0, 10.0), o));    // a degree higher: no ray near
  const RangeView front = Fan({-179.9}, -2.0, 30.0);
  EXPECT_TRUE(front.SawThrough(At(179.95, -2.0, 10.0), o));  // the other way across the wrap
  // One ray stopping at the point is enough to keep it, whatever the others beside it did.
  const RangeView both = Fan({10.0, 10.05, 10.1}, 0.0, 30.0);
  EXPECT_TRUE(both.SawThrough(At(10.05, 0.0, 10.0), o));
  std::vector<Eigen::Vector3d> origins(4, Eigen::Vector3d::Zero());
  std::vector<Eigen::Vector3d> points = {At(10.0, 0.0, 30.0), At(10.05, 0.0, 10.0), At(10.1, 0.0, 30.0), At(9.6, 0.0, 30.0)};
  EXPECT_FALSE(RangeView(origins, points).SawThrough(At(10.05, 0.0, 10.0), o));
  // An empty view judges nothing.
  EXPECT_FALSE(RangeView({}, {}).SawThrough(At(0.0, 0.0, 10.0), o));
}

TEST(FreeSpace, TheGroundThatMiscalibratedLasersSeeApartStaysOccupied) {
  // Each laser of the VLP-16 0.3 degrees off its nominal elevation (1 sigma): at 20 m two lasers
  // see the ground ~15 cm apart, and a ray grazing over the ground one of them saw goes on metres
  // past it. Departures as above, with and without the height tolerance that grows with the range.
  const sim::Simulator s = Campus(4, 6, 0.0, 0.3);
  const std::vector<double> views = {6.5, 7.0, 7.5, 8.0, 8.5, 9.0, 9.5, 10.0};
  FreeSpaceOptions none;
  none.elevation_error = 0.0;
  const auto [left, fixed] = FreeShares(s, 6.0, views);
  const auto [left_none, fixed_none] = FreeShares(s, 6.0, views, none);
  std::printf("beams 0.3 deg off: moving %.3f free, static %.3f; without the tolerance %.3f, %.3f\n", left, fixed,
              left_none, fixed_none);
  RecordProperty("static", ::testing::PrintToString(fixed));
  RecordProperty("static_without_tolerance", ::testing::PrintToString(fixed_none));
  EXPECT_LT(fixed, 0.02);
  EXPECT_GT(fixed_none, 2.0 * fixed);
  EXPECT_GT(left, 0.5);
}

}  // namespace
}  // namespace clic::lidar
