#include <algorithm>
#include <cmath>
#include <thread>

#include "clic/common/assert.h"
#include "clic/common/time.h"
#include "clic/sim/sensors.h"

namespace clic::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kBeamDivergence = 0.003;  // rad, for the intensity footprint

/// Fills the physical fields of a return from the surface it hit.
void SetReturn(const Scene& scene, const SurfaceHit& hit, const Ray& ray, double range, LidarModel model,
               double ambient_noise, LidarPoint* pt) {
  const double albedo = scene.Albedo(hit, kBeamDivergence * hit.t);
  const double refl = std::min(1.0, albedo * scene.MaterialOf(hit).lidar_reflectivity);
  const double cos_inc = std::max(0.05, std::abs(hit.normal.dot(ray.dir)));
  pt->range_mm = static_cast<uint32_t>(std::lround(range * 1000.0));
  if (model == LidarModel::kVlp16) {
    pt->intensity = static_cast<float>(std::clamp(255.0 * refl * std::sqrt(cos_inc), 0.0, 255.0));
  } else {
    const double falloff = std::min(1.0, 100.0 / std::max(1.0, range * range));
    pt->intensity = static_cast<float>(20.0 + 2000.0 * refl * cos_inc * falloff);
    pt->reflectivity = static_cast<uint16_t>(std::clamp(3000.0 * refl, 0.0, 65535.0));
  }
  pt->ambient = static_cast<uint16_t>(std::clamp(40.0 + 150.0 * albedo + ambient_noise, 0.0, 65535.0));
}

/// A return whose beam straddles a depth edge: a second ray at the beam's edge (kBeamDivergence
/// off, in a random direction) finds the other surface; with probability spec.mixed_pixels the
/// range lies between the two (the waveform's peaks merged). Returns the range to report.
double MixedPixel(const Scene& scene, const Ray& ray, double t, const LidarSpec& spec, std::mt19937_64& rng) {
  constexpr double kMinEdge = 0.3;  // m between the two surfaces
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const double phi = 2.0 * M_PI * uniform(rng), u = uniform(rng), mix = uniform(rng);
  const Eigen::Vector3d a = ray.dir.unitOrthogonal(), b = ray.dir.cross(a);
  Ray edge = ray;  // same time
  edge.dir = (ray.dir + kBeamDivergence * (std::cos(phi) * a + std::sin(phi) * b)).normalized();
  SurfaceHit other;
  if (!scene.Intersect(edge, 1e-3, spec.max_range + 1.0, &other)) return t;  // the sky: no second peak
  if (std::abs(other.t - t) <= kMinEdge || mix >= spec.mixed_pixels) return t;
  return t + u * (other.t - t);
}

/// One column (all lasers) of a scan.
void CastColumn(const Scene& scene, const spline::CubicTrajectory& traj, const LidarSpec& spec,
                const LidarGeometry& g, int col, int64_t col_ns, std::mt19937_64& rng, bool noise,
                std::vector<int>* hints, std::vector<LidarPoint>* out) {
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const double encoder = (g.clockwise ? -1.0 : 1.0) * 2.0 * M_PI * col / g.columns;
  spline::Pose pose;
  int64_t pose_ns = std::numeric_limits<int64_t>::min();
  for (int l = 0; l < g.lasers; ++l) {
    LidarPoint& pt = (*out)[l];
    pt.t_ns = col_ns + std::llround(l * g.firing_interval_s * 1e9);
    pt.ring = static_cast<uint16_t>(g.ring[l]);
    if (pt.t_ns != pose_ns) {  // Ouster: one pose per column; Velodyne: one per firing
      const auto p = traj.PoseAt(pt.t_ns);
      CLIC_ASSERT(p.has_value(), "LiDAR point outside the ground-truth trajectory");
      pose = *p;
      pose_ns = pt.t_ns;
    }
    const double az = encoder - g.azimuth_offset[l], el = g.elevation[l];
    const Eigen::Vector3d dir_l(std::cos(az) * std::cos(el), std::sin(az) * std::cos(el), std::sin(el));
    const double el_fired = el + (spec.elevation_error.empty() ? 0.0 : spec.elevation_error[static_cast<size_t>(l)]);
    const Eigen::Vector3d dir_fired(std::cos(az) * std::cos(el_fired), std::sin(az) * std::cos(el_fired), std::sin(el_fired));
    const Eigen::Isometry3d T_w_l = Eigen::Translation3d(pose.p_w_b) * pose.q_w_b * spec.T_imu_lidar;
    Ray ray;
    ray.origin = T_w_l.translation();
    ray.dir = T_w_l.linear() * dir_fired;
    ray.time = NsToSec(pt.t_ns);
    SurfaceHit hit;
    int& hint = (*hints)[l];
    const double ambient_noise = noise ? 5.0 * gauss(rng) : 0.0;
    pt.valid = false;
    if (!scene.Intersect(ray, 1e-3, spec.max_range + 1.0, &hit, &hint)) {
      pt.ambient = static_cast<uint16_t>(std::clamp(60.0 + ambient_noise, 0.0, 65535.0));
      continue;
    }
    double t = hit.t;
    if (spec.mixed_pixels > 0.0) t = MixedPixel(scene, ray, t, spec, rng);
    if (!spec.range_error.empty()) t += spec.range_error[static_cast<size_t>(l)];
    const double range = t + (noise ? (spec.range_noise + spec.range_noise_per_m * hit.t) * gauss(rng) : 0.0);
    const bool dropped = noise && uniform(rng) < spec.dropout;
    if (range < spec.min_range || range > spec.max_range || dropped) continue;
    pt.p = (dir_l * range).cast<float>();
    pt.valid = true;
    pt.label = hit.label;
    SetReturn(scene, hit, ray, range, spec.model, ambient_noise, &pt);
  }
}

}  // namespace

const char* LidarModelName(LidarModel model) {
  switch (model) {
    case LidarModel::kVlp16: return "VLP-16";
    case LidarModel::kOs1_16: return "OS1-16";
    case LidarModel::kOs1_64: return "OS1-64";
  }
  return "?";
}

LidarGeometry GeometryOf(LidarModel model) {
  LidarGeometry g;
  if (model == LidarModel::kVlp16) {
    // Laser ids 0..15 fire in order; their elevations interleave (VLP-16 manual, Table 9-2).
    const double elev[16] = {-15, 1, -13, 3, -11, 5, -9, 7, -7, 9, -5, 11, -3, 13, -1, 15};
    g.lasers = 16;
    g.columns = 1800;
    g.firing_interval_s = 2.304e-6;
    g.organized = false;
    for (double e : elev) {
      g.elevation.push_back(e * kDeg);
      g.azimuth_offset.push_back(0.0);
      g.ring.push_back(static_cast<int>(std::lround((e + 15.0) / 2.0)));  // ring 0 = lowest beam
    }
    return g;
  }
  // Ouster OS1 (gen 1): beams evenly spread over +-16.6 deg, ring 0 = top beam, staggered azimuths.
  g.lasers = model == LidarModel::kOs1_16 ? 16 : 64;
  g.columns = 1024;
  g.organized = true;
  const double stagger[4] = {3.1, 0.9, -1.3, -3.5};
  for (int i = 0; i < g.lasers; ++i) {
    g.elevation.push_back((16.6 - 33.2 * i / (g.lasers - 1)) * kDeg);
    g.azimuth_offset.push_back(stagger[i % 4] * kDeg);
    g.ring.push_back(i);
  }
  return g;
}

LidarScan CastLidarScan(const Scene& scene, const spline::CubicTrajectory& traj, const LidarSpec& spec,
                        int lidar_index, int64_t scan_index, int64_t start_ns, uint64_t seed, bool noise,
                        int threads) {
  const LidarGeometry g = GeometryOf(spec.model);
  const int64_t period_ns = std::llround(1e9 / spec.rate_hz);
  LidarScan scan;
  scan.lidar = lidar_index;
  scan.index = scan_index;
  scan.start_ns = start_ns;
  scan.end_ns = start_ns + period_ns;
  scan.labelled = scene.HasLabels();
  std::vector<std::vector<LidarPoint>> columns(g.columns, std::vector<LidarPoint>(g.lasers));
  // Each laser's previous hit is the next column's first candidate (neighbouring rays).
  std::vector<std::vector<int>> hints(std::max(1, threads), std::vector<int>(g.lasers, -2));
  ParallelFor(g.columns, threads, [&](int col) {
    const int worker = std::min(std::max(1, threads) - 1, col * std::max(1, threads) / g.columns);
    std::mt19937_64 rng(seed ^ (static_cast<uint64_t>(scan_index) * 0x9e3779b97f4a7c15ULL) ^
                        (static_cast<uint64_t>(lidar_index) << 56) ^ static_cast<uint64_t>(col) * 0xbf58476d1ce4e5b9ULL);
    const int64_t col_ns = start_ns + period_ns * col / g.columns;
    CastColumn(scene, traj, spec, g, col, col_ns, rng, noise, &hints[worker], &columns[col]);
  });
  if (g.organized) {
    scan.width = g.columns;
    scan.height = g.lasers;
    scan.points.resize(static_cast<size_t>(g.columns) * g.lasers);
    for (int col = 0; col < g.columns; ++col) {
      for (int l = 0; l < g.lasers; ++l) {
        LidarPoint pt = columns[col][l];
        if (!pt.valid) {  // the driver writes zeros for a missing return
          pt.p.setZero();
          pt.range_mm = 0;
          pt.intensity = 0.0f;
          pt.reflectivity = 0;
        }
        scan.points[static_cast<size_t>(g.ring[l]) * g.columns + col] = pt;
      }
    }
  } else {
    for (const auto& column : columns) {
      for (const LidarPoint& pt : column) {
        if (pt.valid) scan.points.push_back(pt);
      }
    }
    scan.width = static_cast<int>(scan.points.size());
    scan.height = 1;
  }
  return scan;
}

void ParallelFor(int n, int threads, const std::function<void(int)>& fn) {
  threads = std::max(1, std::min(threads, n));
  if (threads == 1) {
    for (int i = 0; i < n; ++i) fn(i);
    return;
  }
  std::vector<std::thread> pool;
  for (int k = 0; k < threads; ++k) {
    pool.emplace_back([&, k] {
      const int begin = n * k / threads, end = n * (k + 1) / threads;
      for (int i = begin; i < end; ++i) fn(i);
    });
  }
  for (std::thread& t : pool) t.join();
}

}  // namespace clic::sim
