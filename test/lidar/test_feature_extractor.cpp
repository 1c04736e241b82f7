#include "clic/lidar/feature_extractor.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <tuple>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

namespace clic::lidar {
namespace {

// ------------------------------------------------------------------ an analytic scene and LiDAR

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kDeg = M_PI / 180.0;

struct Box {
  Eigen::Vector3d lo, hi;
};
/// A vertical cylinder (clipped by the room's floor and ceiling).
struct Cylinder {
  Eigen::Vector2d centre;
  double radius;
};
struct Sphere {
  Eigen::Vector3d centre;
  double radius;
};

/// Sensor at the origin inside `room`; solid boxes, cylinders and spheres in the room. A ray whose
/// room hit falls inside one of `holes` gets no return (an open window: a gap in the ring).
struct Scene {
  Box room;
  std::vector<Box> boxes;
  std::vector<Cylinder> cylinders;
  std::vector<Sphere> spheres;
  std::vector<Box> holes;
};

/// Labels: room faces 2 * axis + (positive side), boxes 10 + 6 b + 2 axis + side, cylinders 100 + i,
/// spheres 200 + i.
constexpr int kFloor = 4;
constexpr int kCylinderLabel = 100;
constexpr int kSphereLabel = 200;
bool IsRoomOrBoxFace(int label) { return label >= 0 && label < kCylinderLabel; }
/// Normal axis of a room or box face label.
int FaceAxis(int label) { return label < 10 ? label / 2 : ((label - 10) % 6) / 2; }

struct Hit {
  double t = kInf;
  int label = -1;
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
};

bool Inside(const Box& b, const Eigen::Vector3d& p) {
  return (p.array() >= b.lo.array()).all() && (p.array() <= b.hi.array()).all();
}

void HitRoom(const Scene& s, const Eigen::Vector3d& d, Hit* hit) {
  Hit room;
  for (int a = 0; a < 3; ++a) {
    if (d[a] == 0.0) continue;
    const bool positive = d[a] > 0.0;
    const double t = (positive ? s.room.hi[a] : s.room.lo[a]) / d[a];
    if (t < room.t) room = Hit{t, 2 * a + positive, -(positive ? 1.0 : -1.0) * Eigen::Vector3d::Unit(a)};
  }
  for (const Box& h : s.holes) {
    if (Inside(h, room.t * d)) return;
  }
  if (room.t < hit->t) *hit = room;
}

void HitBox(const Box& b, int index, const Eigen::Vector3d& d, Hit* hit) {
  double t_in = -kInf, t_out = kInf;
  int axis = -1;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < 1e-15) {
      if (b.lo[a] > 0.0 || b.hi[a] < 0.0) return;
      continue;
    }
    double t1 = b.lo[a] / d[a], t2 = b.hi[a] / d[a];
    if (t1 > t2) std::swap(t1, t2);
    if (t1 > t_in) {
      t_in = t1;
      axis = a;
    }
    t_out = std::min(t_out, t2);
  }
  if (axis < 0 || t_in > t_out || t_in <= 0.0 || t_in >= hit->t) return;
  const bool positive_face = d[axis] < 0.0;  // entering through the hi face when moving down the axis
  *hit = Hit{t_in, 10 + 6 * index + 2 * axis + positive_face,
             (positive_face ? 1.0 : -1.0) * Eigen::Vector3d::Unit(axis)};
}

void HitCylinder(const Cylinder& c, int index, const Eigen::Vector3d& d, Hit* hit) {
  const Eigen::Vector2d dxy = d.head<2>();
  const double a = dxy.squaredNorm(), b = dxy.dot(c.centre), k = c.centre.squaredNorm() - c.radius * c.radius;
  const double disc = b * b - a * k;
  if (a == 0.0 || disc < 0.0) return;
  const double t = (b - std::sqrt(disc)) / a;
  if (t <= 0.0 || t >= hit->t) return;
  Eigen::Vector3d n;
  n << (t * dxy - c.centre) / c.radius, 0.0;
  *hit = Hit{t, kCylinderLabel + index, n};
}

void HitSphere(const Sphere& s, int index, const Eigen::Vector3d& d, Hit* hit) {
  const double b = d.dot(s.centre), disc = b * b - (s.centre.squaredNorm() - s.radius * s.radius);
  if (disc < 0.0) return;
  const double t = b - std::sqrt(disc);
  if (t <= 0.0 || t >= hit->t) return;
  *hit = Hit{t, kSphereLabel + index, (t * d - s.centre) / s.radius};
}

Hit Cast(const Scene& s, const Eigen::Vector3d& d) {
  Hit hit;
  HitRoom(s, d, &hit);
  for (size_t i = 0; i < s.boxes.size(); ++i) HitBox(s.boxes[i], static_cast<int>(i), d, &hit);
  for (size_t i = 0; i < s.cylinders.size(); ++i) HitCylinder(s.cylinders[i], static_cast<int>(i), d, &hit);
  for (size_t i = 0; i < s.spheres.size(); ++i) HitSphere(s.spheres[i], static_cast<int>(i), d, &hit);
  return hit;
}

struct SensorSpec {
  int rings = 16;
  int columns = 1800;
  double elevation_lo_deg = -15.0;
  double elevation_hi_deg = 15.0;
  double azimuth0 = 0.3;  ///< rad, azimuth of column 0
  bool organized = true;  ///< column = azimuth index; else the order of appearance in the ring
  bool row_major = false; ///< point order ring by ring (Ouster) instead of column by column (Velodyne)
  double noise = 0.0;     ///< m, range noise
  double dropout = 0.0;   ///< probability of a lost return
  uint32_t seed = 1;
};

/// What the test knows about each point of a cast scan (aligned with scan.points).
struct Truth {
  int label = -1;
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  int ring = 0, column = 0;  ///< column = azimuth index, also for unorganized scans
  double range = 0.0;
};

struct SimScan {
  LidarScan scan;
  std::vector<Truth> truth;
  /// Point index per (ring, azimuth column), -1 for no return.
  std::vector<std::vector<int>> grid;
};

constexpr int64_t kStartNs = 1'000'000'000;

/// Casts one revolution (0.1 s): column c at t = start + c dt, laser q of the column q dt / rings
/// later, so every point has its own time.
SimScan CastScan(const Scene& scene, const SensorSpec& spec) {
  SimScan out;
  out.scan.start_ns = kStartNs;
  out.scan.rings = spec.rings;
  out.grid.assign(spec.rings, std::vector<int>(spec.columns, -1));
  std::mt19937 rng(spec.seed);
  std::normal_distribution<double> noise(0.0, spec.noise);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::vector<uint32_t> ring_count(spec.rings, 0);
  const int64_t dt_col = 100'000'000 / spec.columns;
  const int outer = spec.row_major ? spec.rings : spec.columns;
  const int inner = spec.row_major ? spec.columns : spec.rings;
  for (int i = 0; i < outer; ++i) {
    for (int j = 0; j < inner; ++j) {
      const int q = spec.row_major ? i : j, c = spec.row_major ? j : i;
      const double e = (spec.elevation_lo_deg + (spec.elevation_hi_deg - spec.elevation_lo_deg) * q / (spec.rings - 1)) * kDeg;
      const double a = spec.azimuth0 + 2.0 * M_PI * c / spec.columns;
      const Eigen::Vector3d d(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e));
      const Hit hit = Cast(scene, d);
      const double r = hit.t + (spec.noise > 0.0 ? noise(rng) : 0.0);
      if (!std::isfinite(hit.t) || (spec.dropout > 0.0 && uniform(rng) < spec.dropout)) continue;
      LidarPoint p;
      p.p = (r * d).cast<float>();
      p.intensity = static_cast<float>(q);
      p.t_ns = kStartNs + c * dt_col + q * (dt_col / spec.rings);
      p.ring = static_cast<uint16_t>(q);
      p.column = spec.organized ? static_cast<uint32_t>(c) : ring_count[q];
      ++ring_count[q];
      out.grid[q][c] = static_cast<int>(out.scan.points.size());
      out.scan.points.push_back(p);
      out.truth.push_back(Truth{hit.label, hit.normal, q, c, r});
    }
  }
  for (const LidarPoint& p : out.scan.points) out.scan.end_ns = std::max(out.scan.end_ns, p.t_ns);
  return out;
}

/// A 16 x 11 x 4.4 m room with a box in front of the far wall (depth discontinuities), a box whose
/// convex corner faces the sensor, a thin pole and a small ball (radius 0.1 m at ~4 m: r / R ~ 40).
Scene TestScene() {
  Scene s;
  s.room = Box{Eigen::Vector3d(-7.0, -5.0, -1.6), Eigen::Vector3d(9.0, 6.0, 2.8)};
  s.boxes.push_back(Box{Eigen::Vector3d(3.0, -0.8, -1.6), Eigen::Vector3d(4.0, 0.4, 0.6)});
  s.boxes.push_back(Box{Eigen::Vector3d(-4.0, -4.0, -1.6), Eigen::Vector3d(-3.0, -3.0, 1.0)});
  s.cylinders.push_back(Cylinder{Eigen::Vector2d(-2.0, 3.5), 0.1});
  s.spheres.push_back(Sphere{Eigen::Vector3d(1.5, -3.8, 0.0), 0.1});
  return s;
}

FeatureOptions UncappedOptions() {
  FeatureOptions o;
  o.max_per_sector = 0;
  o.voxel = 0.0;
  return o;
}

/// Index of each output point in the scan, found by its (unique) time; checks it is a bit-identical copy.
std::vector<int> MatchToScan(const SimScan& sim, const std::vector<LidarPoint>& out) {
  std::unordered_map<int64_t, int> by_time;
  for (size_t i = 0; i < sim.scan.points.size(); ++i) by_time[sim.scan.points[i].t_ns] = static_cast<int>(i);
  std::vector<int> index;
  for (const LidarPoint& p : out) {
    const auto it = by_time.find(p.t_ns);
    EXPECT_NE(it, by_time.end()) << "an output point is not an input point";
    if (it == by_time.end()) continue;
    const LidarPoint& q = sim.scan.points[it->second];
    EXPECT_TRUE(p.p == q.p && p.intensity == q.intensity && p.ring == q.ring && p.column == q.column)
        << "output point differs from the input point with its time";
    index.push_back(it->second);
  }
  return index;
}

/// selected[ring][azimuth column] for the output points.
std::vector<std::vector<uint8_t>> SelectedGrid(const SimScan& sim, const std::vector<LidarPoint>& out, int columns) {
  std::vector<std::vector<uint8_t>> grid(sim.grid.size(), std::vector<uint8_t>(columns, 0));
  for (int i : MatchToScan(sim, out)) grid[sim.truth[i].ring][sim.truth[i].column] = 1;
  return grid;
}

bool AnySelected(const std::vector<uint8_t>& row, int lo, int hi) {
  for (int c = std::max(lo, 0); c <= std::min<int>(hi, row.size() - 1); ++c) {
    if (row[c]) return true;
  }
  return false;
}

/// Label of the point at (ring, c); -1 if none or outside the ring.
int LabelAt(const SimScan& sim, int ring, int c) {
  if (c < 0 || c >= static_cast<int>(sim.grid[ring].size()) || sim.grid[ring][c] < 0) return -1;
  return sim.truth[sim.grid[ring][c]].label;
}

// ------------------------------------------------------------------ selection on the scene

SensorSpec Ouster64() {
  SensorSpec ouster;
  ouster.rings = 64;
  ouster.columns = 1024;
  ouster.elevation_lo_deg = -22.5;
  ouster.elevation_hi_deg = 22.5;
  ouster.row_major = true;
  return ouster;
}

/// A "clean" plane point: its label holds n + 1 points to each side and the incidence is < 70 deg.
/// With no cap, each is either picked or suppressed by a pick within n points of its ring.
void ExpectCleanPlanePointsCovered(const Scene& scene, const SensorSpec& spec) {
  const SimScan sim = CastScan(scene, spec);
  const FeatureOptions o = UncappedOptions();
  const int n = o.neighbors;
  const auto selected = SelectedGrid(sim, ExtractPlanarPoints(sim.scan, o), spec.columns);
  int clean = 0, covered = 0;
  for (int q = 0; q < spec.rings; ++q) {
    for (int c = n + 1; c + n + 1 < spec.columns; ++c) {
      const int label = LabelAt(sim, q, c);
      if (!IsRoomOrBoxFace(label)) continue;
      bool same = true;
      for (int j = c - n - 1; j <= c + n + 1; ++j) same = same && LabelAt(sim, q, j) == label;
      const Truth& t = sim.truth[sim.grid[q][c]];
      const Eigen::Vector3d ray = sim.scan.points[sim.grid[q][c]].p.cast<double>().normalized();
      if (!same || std::abs(ray.dot(t.normal)) < std::cos(70.0 * kDeg)) continue;
      ++clean;
      if (AnySelected(selected[q], c - n, c + n)) ++covered;
    }
  }
  EXPECT_GT(clean, spec.rings * spec.columns / 3);
  EXPECT_EQ(covered, clean);
}

/// An 80 x 31 m hall with the sensor 1 m from a long wall (incidences from 0 to ~90 deg on it).
Scene Corridor() {
  Scene s;
  s.room = Box{Eigen::Vector3d(-40.0, -1.0, -1.6), Eigen::Vector3d(40.0, 30.0, 2.8)};
  return s;
}

TEST(ExtractPlanarPoints, EveryCleanPlanePointIsSelectedOrWithinTheSuppressionOfAPick) {
  ExpectCleanPlanePointsCovered(TestScene(), SensorSpec{});
  ExpectCleanPlanePointsCovered(TestScene(), Ouster64());
  ExpectCleanPlanePointsCovered(Corridor(), SensorSpec{});
  ExpectCleanPlanePointsCovered(Corridor(), Ouster64());
}

TEST(ExtractPlanarPoints, NothingWithinTwoPointsOfAVerticalEdgeOrOnThePoleAndBall) {
  const SimScan sim = CastScan(TestScene(), SensorSpec{});
  const auto selected = SelectedGrid(sim, ExtractPlanarPoints(sim.scan, UncappedOptions()), 1800);
  int edges = 0;
  for (int q = 0; q < 16; ++q) {
    for (int c = 0; c + 1 < 1800; ++c) {
      const int a = LabelAt(sim, q, c), b = LabelAt(sim, q, c + 1);
      if (a == b || a < 0 || b < 0) continue;
      // Edges between vertical faces: room corners, the box's convex corner, silhouettes.
      const bool vertical = a < kCylinderLabel && b < kCylinderLabel && FaceAxis(a) != 2 && FaceAxis(b) != 2;
      if (!vertical) continue;
      ++edges;
      EXPECT_FALSE(AnySelected(selected[q], c - 1, c + 2)) << "ring " << q << " edge at column " << c;
    }
  }
  EXPECT_GE(edges, 100);  // 112 in this scene
  int curved = 0;
  for (size_t i = 0; i < sim.truth.size(); ++i) {
    if (sim.truth[i].label < kCylinderLabel) continue;
    ++curved;
    EXPECT_FALSE(selected[sim.truth[i].ring][sim.truth[i].column]) << "label " << sim.truth[i].label;
  }
  EXPECT_GT(curved, 16 * 12);
}

TEST(ExtractPlanarPoints, DepthDiscontinuityRejectsBothSidesOfTheSilhouette) {
  const SimScan sim = CastScan(TestScene(), SensorSpec{});
  FeatureOptions o = UncappedOptions();
  // Occluded edges are rejected by depth_jump alone: without it, this loose threshold would pass
  // the points 2..n away from a silhouette (c ~ 0.0035 .. 0.008 there).
  o.reject_unreliable = false;
  o.planar_threshold = 0.01;
  const auto selected = SelectedGrid(sim, ExtractPlanarPoints(sim.scan, o), 1800);
  int silhouettes = 0;
  for (int q = 0; q < 16; ++q) {
    for (int c = 0; c + 1 < 1800; ++c) {
      if (sim.grid[q][c] < 0 || sim.grid[q][c + 1] < 0) continue;
      const double ra = sim.truth[sim.grid[q][c]].range, rb = sim.truth[sim.grid[q][c + 1]].range;
      if (std::abs(ra - rb) < 0.5 * std::min(ra, rb)) continue;
      ++silhouettes;
      // The near object's last points and the occluded far wall's first n points.
      EXPECT_FALSE(AnySelected(selected[q], c - o.neighbors + 1, c + o.neighbors)) << "ring " << q << " col " << c;
    }
  }
  EXPECT_GE(silhouettes, 2 * 16);
}

TEST(ExtractPlanarPoints, GrazingSurfacesAreRejectedOnlyWhenAsked) {
  // A long corridor wall 1 m to the side: along the ring the incidence passes 75 deg within 15 deg
  // of the corridor's axis, 3.9 m away and more.
  const SimScan sim = CastScan(Corridor(), SensorSpec{});
  FeatureOptions o = UncappedOptions();
  o.max_range = 30.0;
  const auto count_grazing = [&](const FeatureOptions& options) {
    int grazing = 0;
    for (int i : MatchToScan(sim, ExtractPlanarPoints(sim.scan, options))) {
      const Truth& t = sim.truth[i];
      const Eigen::Vector3d ray = sim.scan.points[i].p.cast<double>().normalized();
      if (t.label == 2 && std::abs(ray.dot(t.normal)) < std::cos(80.0 * kDeg)) ++grazing;
    }
    return grazing;
  };
  EXPECT_EQ(count_grazing(o), 0);
  o.reject_unreliable = false;
  EXPECT_GT(count_grazing(o), 20);
}

TEST(ExtractPlanarPoints, RangesOutsideTheLimitsAreIgnored) {
  const SimScan sim = CastScan(TestScene(), SensorSpec{});
  FeatureOptions o = UncappedOptions();
  o.min_range = 5.0;
  o.max_range = 8.0;
  FeatureStats stats;
  const std::vector<LidarPoint> out = ExtractPlanarPoints(sim.scan, o, &stats);
  size_t in_range = 0;
  for (const LidarPoint& p : sim.scan.points) in_range += p.p.norm() >= 5.0f && p.p.norm() <= 8.0f;
  EXPECT_EQ(stats.in_range, in_range);
  ASSERT_GT(out.size(), 100u);
  for (const LidarPoint& p : out) {
    EXPECT_GE(p.p.norm(), 5.0f);
    EXPECT_LE(p.p.norm(), 8.0f);
  }
}

TEST(ExtractPlanarPoints, SectorCapsAndSuppressionHold) {
  const SimScan sim = CastScan(TestScene(), SensorSpec{});
  for (int cap : {1, 3, 20}) {
    FeatureOptions o;
    o.voxel = 0.0;
    o.max_per_sector = cap;
    const std::vector<LidarPoint> out = ExtractPlanarPoints(sim.scan, o);
    // Every ray returns, so a point's index in its ring is its column: sector = column * 6 / 1800.
    std::map<std::pair<int, int>, int> per_sector;
    std::vector<std::vector<int>> columns(16);
    for (int i : MatchToScan(sim, out)) {
      ++per_sector[{sim.truth[i].ring, sim.truth[i].column * o.sectors / 1800}];
      columns[sim.truth[i].ring].push_back(sim.truth[i].column);
    }
    for (const auto& [key, count] : per_sector) EXPECT_LE(count, cap) << "ring " << key.first << " sector " << key.second;
    // Most sectors see plenty of planar candidates and reach the cap.
    int full = 0;
    for (const auto& [key, count] : per_sector) full += count == cap;
    EXPECT_GE(full, 16 * 6 * 3 / 4) << "cap " << cap;
    for (auto& ring : columns) {
      std::sort(ring.begin(), ring.end());
      for (size_t k = 1; k < ring.size(); ++k) EXPECT_GT(ring[k] - ring[k - 1], o.neighbors);
    }
  }
}

TEST(ExtractPlanarPoints, OutputIsTimeSortedRealPointsAndStatsAddUp) {
  const SimScan sim = CastScan(TestScene(), SensorSpec{});
  FeatureStats stats;
  const std::vector<LidarPoint> out = ExtractPlanarPoints(sim.scan, FeatureOptions{}, &stats);
  EXPECT_TRUE(std::is_sorted(out.begin(), out.end(), [](const LidarPoint& a, const LidarPoint& b) { return a.t_ns < b.t_ns; }));
  EXPECT_EQ(MatchToScan(sim, out).size(), out.size());
  EXPECT_EQ(stats.input, sim.scan.points.size());
  EXPECT_EQ(stats.output, out.size());
  EXPECT_GE(stats.input, stats.in_range);
  EXPECT_GT(stats.in_range, stats.planar);
  EXPECT_GT(stats.planar, stats.output);
  EXPECT_LE(stats.planar, 16u * 6u * 20u);
  // The voxel filter leaves at most one point per 0.4 m voxel.
  std::set<std::tuple<int, int, int>> voxels;
  for (const LidarPoint& p : out) {
    const Eigen::Vector3d v = (p.p.cast<double>() / 0.4).array().floor();
    EXPECT_TRUE(voxels.insert({int(v.x()), int(v.y()), int(v.z())}).second);
  }
}

// ------------------------------------------------------------------ orders and organizations

std::vector<int64_t> Times(const std::vector<LidarPoint>& points) {
  std::vector<int64_t> t;
  for (const LidarPoint& p : points) t.push_back(p.t_ns);
  return t;
}

TEST(ExtractPlanarPoints, OrganizedUnorganizedAndShuffledScansAgree) {
  SensorSpec spec;
  spec.dropout = 0.01;  // isolated lost returns: gaps of at most max_column_gap columns
  const SimScan organized = CastScan(TestScene(), spec);
  spec.organized = false;
  const SimScan unorganized = CastScan(TestScene(), spec);
  ASSERT_EQ(organized.scan.points.size(), unorganized.scan.points.size());
  LidarScan shuffled = organized.scan;
  std::mt19937 rng(7);
  std::shuffle(shuffled.points.begin(), shuffled.points.end(), rng);

  const FeatureOptions o;
  const std::vector<int64_t> a = Times(ExtractPlanarPoints(organized.scan, o));
  EXPECT_GT(a.size(), 500u);
  EXPECT_EQ(Times(ExtractPlanarPoints(unorganized.scan, o)), a);
  EXPECT_EQ(Times(ExtractPlanarPoints(shuffled, o)), a);
}

TEST(ExtractPlanarPoints, HolesSplitOrganizedRingsButChangeLittle) {
  Scene scene = TestScene();
  // An open window in the left wall (y = 6): 2 m wide, rays through it get no return.
  scene.holes.push_back(Box{Eigen::Vector3d(0.0, 5.9, -0.5), Eigen::Vector3d(2.0, 6.1, 1.5)});
  SensorSpec spec;
  const SimScan organized = CastScan(scene, spec);
  spec.organized = false;
  const SimScan unorganized = CastScan(scene, spec);
  const FeatureOptions o = UncappedOptions();
  const auto a = SelectedGrid(organized, ExtractPlanarPoints(organized.scan, o), 1800);
  const auto b = SelectedGrid(unorganized, ExtractPlanarPoints(unorganized.scan, o), 1800);
  // Differences only near the hole: within 3n columns of a missing return.
  int same = 0, differ = 0;
  for (int q = 0; q < 16; ++q) {
    for (int c = 0; c < 1800; ++c) {
      if (!a[q][c] && !b[q][c]) continue;
      if (a[q][c] == b[q][c]) {
        ++same;
        continue;
      }
      ++differ;
      bool near_gap = false;
      for (int j = c - 3 * o.neighbors; j <= c + 3 * o.neighbors; ++j) near_gap = near_gap || (j >= 0 && j < 1800 && organized.grid[q][j] < 0);
      EXPECT_TRUE(near_gap) << "ring " << q << " col " << c;
    }
  }
  EXPECT_GT(differ, 0);  // the organized rings do break at the hole
  EXPECT_LT(differ, same / 20);
}

TEST(ExtractPlanarPoints, EmptyAndTinyScans) {
  FeatureStats stats;
  stats.input = 99;
  EXPECT_TRUE(ExtractPlanarPoints(LidarScan{}, FeatureOptions{}, &stats).empty());
  EXPECT_EQ(stats.input, 0u);
  EXPECT_EQ(stats.in_range, 0u);
  EXPECT_EQ(stats.planar, 0u);
  EXPECT_EQ(stats.output, 0u);

  // One ring of 2n + 1 collinear points on a wall 5 m away: exactly one full window.
  LidarScan line;
  for (int i = 0; i < 11; ++i) {
    LidarPoint p;
    p.p = Eigen::Vector3f(5.0f, 0.02f * (i - 5), 0.0f);
    p.t_ns = 100 - i;  // times need not follow the column order
    p.ring = 7;
    p.column = static_cast<uint32_t>(i);
    line.points.push_back(p);
  }
  const std::vector<LidarPoint> one = ExtractPlanarPoints(line, FeatureOptions{}, &stats);
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0].column, 5u);
  EXPECT_EQ(stats.input, 11u);
  EXPECT_EQ(stats.in_range, 11u);
  EXPECT_EQ(stats.planar, 1u);
  EXPECT_EQ(stats.output, 1u);
  line.points.pop_back();  // 2n points: no full window
  EXPECT_TRUE(ExtractPlanarPoints(line, FeatureOptions{}, &stats).empty());
  EXPECT_EQ(stats.in_range, 10u);

  // A few points on many rings, one at the origin, a NaN, a huge ring index.
  LidarScan odd;
  for (int i = 0; i < 5; ++i) {
    LidarPoint p;
    p.p = Eigen::Vector3f(3.0f, float(i), 0.0f);
    p.ring = static_cast<uint16_t>(i * 1000);
    odd.points.push_back(p);
  }
  odd.points[1].p.setZero();
  odd.points[2].p.x() = std::numeric_limits<float>::quiet_NaN();
  odd.points[4].ring = 65535;
  EXPECT_TRUE(ExtractPlanarPoints(odd, FeatureOptions{}, &stats).empty());
  EXPECT_EQ(stats.input, 5u);
  EXPECT_EQ(stats.in_range, 3u);
}

TEST(ExtractPlanarPoints, TheSmoothestPointOfASectorIsPickedFirst) {
  // A line 5 m away with mm bumps everywhere except columns 35..45: only column 40's window is
  // straight, though every point is well below the threshold.
  LidarScan scan;
  for (int i = 0; i < 80; ++i) {
    LidarPoint p;
    const float bump = (i >= 35 && i <= 45) ? 0.0f : 0.002f * static_cast<float>((i * 7919) % 13) / 13.0f;
    p.p = Eigen::Vector3f(5.0f + bump, 0.02f * (i - 40), 0.0f);
    p.t_ns = i;
    p.column = static_cast<uint32_t>(i);
    scan.points.push_back(p);
  }
  FeatureOptions o = UncappedOptions();
  o.sectors = 1;
  o.max_per_sector = 1;
  const std::vector<LidarPoint> one = ExtractPlanarPoints(scan, o);
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0].column, 40u);
  o.max_per_sector = 0;
  EXPECT_GT(ExtractPlanarPoints(scan, o).size(), 5u);
}

TEST(ExtractPlanarPoints, NoisyScanKeepsPlanarPointsOnEveryWall) {
  SensorSpec spec;
  spec.noise = 0.02;  // the simulator's range noise
  spec.dropout = 0.005;
  const SimScan sim = CastScan(TestScene(), spec);
  FeatureStats stats;
  const std::vector<LidarPoint> out = ExtractPlanarPoints(sim.scan, FeatureOptions{}, &stats);
  std::map<int, int> per_label;
  for (int i : MatchToScan(sim, out)) ++per_label[sim.truth[i].label];
  std::printf("noisy 16x1800 scene: %zu in range, %zu planar, %zu after the voxel filter; walls:", stats.in_range,
              stats.planar, stats.output);
  for (int wall = 0; wall < 4; ++wall) std::printf(" %d", per_label[wall]);
  std::printf(", floor %d\n", per_label[kFloor]);
  for (int wall = 0; wall < 4; ++wall) EXPECT_GE(per_label[wall], 40) << "wall " << wall;
  EXPECT_GE(per_label[kFloor], 40);
}

// ------------------------------------------------------------------ voxel filter

std::vector<LidarPoint> RandomCloud(size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-3.0f, 3.0f);
  std::vector<LidarPoint> points(n);
  for (size_t i = 0; i < n; ++i) {
    points[i].p = Eigen::Vector3f(u(rng), u(rng), 0.3f * u(rng));
    points[i].intensity = u(rng);
    points[i].t_ns = static_cast<int64_t>(rng());
    points[i].ring = static_cast<uint16_t>(i % 16);
    points[i].column = static_cast<uint32_t>(i);
  }
  return points;
}

bool BitIdentical(const LidarPoint& a, const LidarPoint& b) {
  return std::memcmp(a.p.data(), b.p.data(), sizeof(float) * 3) == 0 && std::memcmp(&a.intensity, &b.intensity, sizeof(float)) == 0 &&
         a.t_ns == b.t_ns && a.ring == b.ring && a.column == b.column;
}

TEST(VoxelDownsample, KeepsTheRealPointNearestToEachVoxelsCentroid) {
  const std::vector<LidarPoint> points = RandomCloud(5000, 3);
  const double voxel = 0.5;
  using Key = std::tuple<int64_t, int64_t, int64_t>;
  const auto key = [&](const LidarPoint& p) {
    return Key(int64_t(std::floor(double(p.p.x()) / voxel)), int64_t(std::floor(double(p.p.y()) / voxel)),
               int64_t(std::floor(double(p.p.z()) / voxel)));
  };
  std::map<Key, std::vector<size_t>> members;
  std::vector<Key> first_seen;
  for (size_t i = 0; i < points.size(); ++i) {
    auto& m = members[key(points[i])];
    if (m.empty()) first_seen.push_back(key(points[i]));
    m.push_back(i);
  }
  const std::vector<LidarPoint> out = VoxelDownsample(points, voxel);
  ASSERT_EQ(out.size(), members.size());
  for (size_t v = 0; v < out.size(); ++v) {
    ASSERT_EQ(key(out[v]), first_seen[v]) << "voxels in the order of first appearance";
    const std::vector<size_t>& m = members[first_seen[v]];
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (size_t i : m) centroid += points[i].p.cast<double>();
    centroid /= double(m.size());
    size_t nearest = m[0];
    for (size_t i : m) {
      if ((points[i].p.cast<double>() - centroid).norm() < (points[nearest].p.cast<double>() - centroid).norm()) nearest = i;
    }
    EXPECT_TRUE(BitIdentical(out[v], points[nearest])) << "voxel " << v << " of " << m.size() << " points";
  }
}

TEST(VoxelDownsample, ZeroVoxelIsIdentityAndNonFinitePointsAreDropped) {
  std::vector<LidarPoint> points = RandomCloud(50, 4);
  const std::vector<LidarPoint> same = VoxelDownsample(points, 0.0);
  ASSERT_EQ(same.size(), points.size());
  for (size_t i = 0; i < points.size(); ++i) EXPECT_TRUE(BitIdentical(same[i], points[i]));
  EXPECT_TRUE(VoxelDownsample({}, 0.4).empty());
  points[3].p.y() = std::numeric_limits<float>::infinity();
  points[7].p.z() = std::numeric_limits<float>::quiet_NaN();
  const std::vector<LidarPoint> out = VoxelDownsample(points, 100.0);  // one voxel per octant
  for (const LidarPoint& p : out) EXPECT_TRUE(p.p.allFinite());
  // Far points (beyond the +-2^20 voxel index range) do not crash.
  points[0].p.x() = 1e30f;
  EXPECT_FALSE(VoxelDownsample(points, 0.01).empty());
}

// ------------------------------------------------------------------ timing (printed, not asserted)

double MedianMs(const LidarScan& scan, const FeatureOptions& o, size_t* output) {
  std::vector<double> ms;
  for (int k = 0; k < 30; ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    *output = ExtractPlanarPoints(scan, o).size();
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::nth_element(ms.begin(), ms.begin() + ms.size() / 2, ms.end());
  return ms[ms.size() / 2];
}

TEST(ExtractPlanarPoints, TimingIsPrinted) {
  SensorSpec velodyne;
  velodyne.noise = 0.02;
  SensorSpec ouster = Ouster64();
  ouster.noise = 0.02;
  for (const SensorSpec& spec : {velodyne, ouster}) {
    const SimScan sim = CastScan(TestScene(), spec);
    size_t output = 0;
    const double ms = MedianMs(sim.scan, FeatureOptions{}, &output);
    std::printf("%dx%d scan, %zu points -> %zu: %.2f ms (median of 30)\n", spec.rings, spec.columns,
                sim.scan.points.size(), output, ms);
    EXPECT_GT(output, 0u);
  }
}

}  // namespace
}  // namespace clic::lidar
