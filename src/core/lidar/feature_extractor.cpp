#include "clic/lidar/feature_extractor.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "clic/common/assert.h"

namespace clic::lidar {
namespace {

constexpr float kNotPlanar = std::numeric_limits<float>::infinity();

/// An in-range point in ring order.
struct RingPoint {
  Eigen::Vector3f p;
  float range;
  uint32_t column;
  uint32_t src;  ///< index in the scan
};

/// The in-range points grouped by ring (ring q is pts[begin[q], begin[q + 1])), each ring ordered
/// by column (ties: input order).
struct Rings {
  std::vector<RingPoint> pts;
  std::vector<uint32_t> begin;
};

bool InRange(float r, const FeatureOptions& o) { return std::isfinite(r) && r >= o.min_range && r <= o.max_range; }

/// Range filter and a counting sort by ring (stable: each ring keeps the input order; two passes
/// over the scan, the second recomputing r), then a sort by column of the rings not yet ordered.
Rings GroupByRing(const LidarScan& scan, const FeatureOptions& o) {
  Rings rings;
  for (const LidarPoint& q : scan.points) {
    if (!InRange(q.p.norm(), o)) continue;
    if (q.ring + 2u > rings.begin.size()) rings.begin.resize(q.ring + 2u, 0);
    ++rings.begin[q.ring + 1];
  }
  if (rings.begin.empty()) return rings;
  const size_t num_rings = rings.begin.size() - 1;
  for (size_t q = 0; q < num_rings; ++q) rings.begin[q + 1] += rings.begin[q];
  std::vector<uint32_t> fill(rings.begin.begin(), rings.begin.end() - 1);
  rings.pts.resize(rings.begin.back());
  for (size_t i = 0; i < scan.points.size(); ++i) {
    const LidarPoint& q = scan.points[i];
    const float r = q.p.norm();
    if (InRange(r, o)) rings.pts[fill[q.ring]++] = RingPoint{q.p, r, q.column, static_cast<uint32_t>(i)};
  }
  const auto by_column = [](const RingPoint& a, const RingPoint& b) {
    return a.column < b.column || (a.column == b.column && a.src < b.src);
  };
  for (size_t q = 0; q < num_rings; ++q) {
    const auto first = rings.pts.begin() + rings.begin[q], last = rings.pts.begin() + rings.begin[q + 1];
    if (!std::is_sorted(first, last, by_column)) std::sort(first, last, by_column);
  }
  return rings;
}

/// Segment id of each point: a new segment starts at each ring, after a column gap
/// (column_b - column_a > max_column_gap) and at a depth jump (|r_b - r_a| > depth_jump min(r_a, r_b)).
std::vector<uint32_t> LabelSegments(const Rings& rings, const FeatureOptions& o) {
  std::vector<uint32_t> seg(rings.pts.size());
  const float jump = static_cast<float>(o.depth_jump);
  const int64_t gap = o.max_column_gap;
  uint32_t id = 0;
  for (size_t q = 0; q + 1 < rings.begin.size(); ++q) {
    for (uint32_t k = rings.begin[q]; k < rings.begin[q + 1]; ++k) {
      if (k > rings.begin[q]) {
        const RingPoint& a = rings.pts[k - 1];
        const RingPoint& b = rings.pts[k];
        const bool column_gap = static_cast<int64_t>(b.column) - static_cast<int64_t>(a.column) > gap;
        const bool depth_gap = std::abs(b.range - a.range) > jump * std::min(a.range, b.range);
        if (column_gap || depth_gap) ++id;
      }
      seg[k] = id;
    }
    ++id;
  }
  return seg;
}

/// Smoothness of the point w[n] of the window w[0..2n] whose coordinate sum is `sum`:
///   v = sum_{j != n} (w_j - w_n) = sum - (2n+1) w_n,  t = unit(w_{2n} - w_0),
///   c = |v - (v.t) t| / (2n r_n).
/// kNotPlanar if reject_unreliable and the beam is nearly parallel to the surface along the ring:
/// |t . w_n| / r_n > sin_max_incidence.
float Smoothness(const RingPoint* w, const Eigen::Vector3d& sum, int n, bool reject_unreliable,
                 double sin_max_incidence) {
  const Eigen::Vector3d pk = w[n].p.cast<double>();
  Eigen::Vector3d v = sum - (2 * n + 1) * pk;
  const Eigen::Vector3d chord = (w[2 * n].p - w[0].p).cast<double>();
  const double chord_norm = chord.norm();
  const double r = w[n].range;
  if (chord_norm > 0.0) {
    const Eigen::Vector3d t = chord / chord_norm;
    if (reject_unreliable && std::abs(t.dot(pk)) > sin_max_incidence * r) return kNotPlanar;
    v -= v.dot(t) * t;
  }
  return static_cast<float>(v.norm() / (2.0 * n * r));
}

/// Smoothness of every point; kNotPlanar where the window k-n..k+n leaves the ring or the point's
/// segment. The window sum slides along the ring (two updates per point).
std::vector<float> ComputeSmoothness(const Rings& rings, const std::vector<uint32_t>& seg, const FeatureOptions& o) {
  const int n = o.neighbors;
  const double sin_max = std::sin(o.max_incidence_deg * M_PI / 180.0);
  std::vector<float> c(rings.pts.size(), kNotPlanar);
  for (size_t q = 0; q + 1 < rings.begin.size(); ++q) {
    const int64_t first = rings.begin[q], last = rings.begin[q + 1];
    if (last - first < 2 * n + 1) continue;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (int64_t j = first; j < first + 2 * n; ++j) sum += rings.pts[j].p.cast<double>();
    for (int64_t k = first + n; k + n < last; ++k) {
      sum += rings.pts[k + n].p.cast<double>();
      if (seg[k - n] == seg[k + n]) c[k] = Smoothness(&rings.pts[k - n], sum, n, o.reject_unreliable, sin_max);
      sum -= rings.pts[k - n].p.cast<double>();
    }
  }
  return c;
}

/// Per ring and sector: candidates with c < planar_threshold, smoothest first (ties: ring order),
/// at most max_per_sector (0 = all), each pick suppressing its n neighbours on each side within
/// its segment. Returns the scan indices of the picks.
std::vector<uint32_t> SelectPlanar(const Rings& rings, const std::vector<uint32_t>& seg, const std::vector<float>& c,
                                   const FeatureOptions& o) {
  const int n = o.neighbors;
  const int sectors = o.sectors;
  const float threshold = static_cast<float>(o.planar_threshold);
  const size_t cap = o.max_per_sector > 0 ? static_cast<size_t>(o.max_per_sector) : rings.pts.size();
  std::vector<uint8_t> suppressed(rings.pts.size(), 0);
  // (bits of c, index): c >= 0, so its IEEE bits order like c; ties go to the lower index.
  std::vector<uint64_t> candidates;
  std::vector<uint32_t> picked;
  for (size_t q = 0; q + 1 < rings.begin.size(); ++q) {
    const int64_t first = rings.begin[q], size = rings.begin[q + 1] - first;
    for (int s = 0; s < sectors; ++s) {
      candidates.clear();
      const int64_t lo = first + size * s / sectors, hi = first + size * (s + 1) / sectors;
      for (int64_t k = lo; k < hi; ++k) {
        if (!(c[k] < threshold)) continue;
        uint32_t bits;
        std::memcpy(&bits, &c[k], sizeof(bits));
        candidates.push_back((uint64_t{bits} << 32) | static_cast<uint64_t>(k));
      }
      std::sort(candidates.begin(), candidates.end());
      size_t count = 0;
      for (const uint64_t candidate : candidates) {
        const uint32_t k = static_cast<uint32_t>(candidate & 0xffffffffu);
        if (count >= cap) break;
        if (suppressed[k]) continue;
        picked.push_back(rings.pts[k].src);
        ++count;
        const int64_t a = std::max<int64_t>(first, int64_t{k} - n);
        const int64_t b = std::min<int64_t>(first + size - 1, int64_t{k} + n);
        for (int64_t j = a; j <= b; ++j) {
          if (seg[j] == seg[k]) suppressed[j] = 1;
        }
      }
    }
  }
  return picked;
}

/// Voxel index per axis is biased into [0, 2^21): 21 bits each in a 63-bit key.
constexpr int64_t kVoxelBias = int64_t{1} << 20;

uint64_t VoxelKey(const Eigen::Vector3f& p, double voxel) {
  uint64_t key = 0;
  for (int a = 0; a < 3; ++a) {
    const double idx = std::floor(static_cast<double>(p[a]) / voxel);
    const int64_t i = static_cast<int64_t>(std::clamp(idx, -double(kVoxelBias), double(kVoxelBias - 1))) + kVoxelBias;
    key = (key << 21) | static_cast<uint64_t>(i);
  }
  return key;
}

/// Open-addressing (linear probing) map from voxel key to a dense voxel id 0, 1, ... in order of
/// insertion; one allocation for the whole table.
class VoxelIds {
 public:
  explicit VoxelIds(size_t max_voxels) {
    size_t capacity = 16;
    while (capacity < 2 * max_voxels) capacity <<= 1;
    mask_ = capacity - 1;
    slots_.assign(capacity, Slot{0, -1});
  }
  /// Id of `key`, inserting it with the next id if new.
  int32_t FindOrInsert(uint64_t key) {
    // splitmix64 finalizer: spreads neighbouring voxel keys over the table.
    uint64_t h = key + 0x9e3779b97f4a7c15ull;
    h = (h ^ (h >> 30)) * 0xbf58476d1ce4e5b9ull;
    h = (h ^ (h >> 27)) * 0x94d049bb133111ebull;
    h ^= h >> 31;
    for (size_t i = h & mask_;; i = (i + 1) & mask_) {
      Slot& s = slots_[i];
      if (s.id < 0) {
        s = Slot{key, size_++};
        return s.id;
      }
      if (s.key == key) return s.id;
    }
  }
  int32_t size() const { return size_; }

 private:
  struct Slot {
    uint64_t key;
    int32_t id;
  };
  std::vector<Slot> slots_;
  size_t mask_ = 0;
  int32_t size_ = 0;
};

void ValidateOptions(const FeatureOptions& o) {
  CLIC_ASSERT(o.neighbors >= 1, "FeatureOptions::neighbors must be >= 1");
  CLIC_ASSERT(o.sectors >= 1, "FeatureOptions::sectors must be >= 1");
  CLIC_ASSERT(o.max_per_sector >= 0, "FeatureOptions::max_per_sector must be >= 0 (0 = no cap)");
  CLIC_ASSERT(o.max_column_gap >= 1, "FeatureOptions::max_column_gap must be >= 1");
  CLIC_ASSERT(o.min_range <= o.max_range, "FeatureOptions: min_range > max_range");
  CLIC_ASSERT(o.depth_jump > 0.0, "FeatureOptions::depth_jump must be > 0");
}

}  // namespace

std::vector<LidarPoint> VoxelDownsample(const std::vector<LidarPoint>& points, double voxel) {
  if (!(voxel > 0.0)) return points;
  VoxelIds ids(points.size());
  std::vector<int32_t> voxel_of(points.size(), -1);
  std::vector<Eigen::Vector4d> sums;  // (sum x, sum y, sum z, count) per voxel id
  sums.reserve(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    if (!points[i].p.allFinite()) continue;
    const int32_t id = ids.FindOrInsert(VoxelKey(points[i].p, voxel));
    if (id == static_cast<int32_t>(sums.size())) sums.push_back(Eigen::Vector4d::Zero());
    sums[id] += Eigen::Vector4d(points[i].p.x(), points[i].p.y(), points[i].p.z(), 1.0);
    voxel_of[i] = id;
  }
  /// Keep argmin_i |p_i - centroid|^2 per voxel, centroid = sum / count.
  std::vector<double> best_d2(sums.size(), std::numeric_limits<double>::infinity());
  std::vector<uint32_t> best(sums.size(), 0);
  for (size_t i = 0; i < points.size(); ++i) {
    const int32_t id = voxel_of[i];
    if (id < 0) continue;
    const Eigen::Vector3d centroid = sums[id].head<3>() / sums[id][3];
    const double d2 = (points[i].p.cast<double>() - centroid).squaredNorm();
    if (d2 < best_d2[id]) {
      best_d2[id] = d2;
      best[id] = static_cast<uint32_t>(i);
    }
  }
  std::vector<LidarPoint> out;
  out.reserve(best.size());
  for (uint32_t i : best) out.push_back(points[i]);
  return out;
}

std::vector<LidarPoint> ExtractPlanarPoints(const LidarScan& scan, const FeatureOptions& options, FeatureStats* stats) {
  ValidateOptions(options);
  FeatureOptions o = options;
  o.neighbors = std::max(o.neighbors, 1);
  o.sectors = std::max(o.sectors, 1);
  o.max_column_gap = std::max(o.max_column_gap, 1);

  const Rings rings = GroupByRing(scan, o);
  const std::vector<uint32_t> seg = LabelSegments(rings, o);
  const std::vector<float> c = ComputeSmoothness(rings, seg, o);
  const std::vector<uint32_t> picked = SelectPlanar(rings, seg, c, o);

  std::vector<LidarPoint> planar;
  planar.reserve(picked.size());
  for (uint32_t i : picked) planar.push_back(scan.points[i]);
  std::vector<LidarPoint> out = VoxelDownsample(planar, o.voxel);
  std::stable_sort(out.begin(), out.end(), [](const LidarPoint& a, const LidarPoint& b) { return a.t_ns < b.t_ns; });
  if (stats) {
    stats->input = scan.points.size();
    stats->in_range = rings.pts.size();
    stats->planar = picked.size();
    stats->output = out.size();
  }
  return out;
}

}  // namespace clic::lidar
