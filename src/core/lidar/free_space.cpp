#include "clic/lidar/free_space.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace clic::lidar {
namespace {

constexpr double kBinRad = 0.5 * M_PI / 180.0;
constexpr int kAzBins = 720;                 // 360 degrees
constexpr int kElBins = 240;                 // -60 .. 60 degrees
constexpr double kMinElevation = -M_PI / 3;  // rays steeper than 60 degrees are not kept
constexpr double kMinRange = 0.5;
constexpr double kOffsetPerM = 0.003;  // the nearest ray may pass this much farther per m of range
constexpr double kRegistration = 0.03;  // m: the drift between the map and a view, across the ground
constexpr double kMinDrop = 0.3;       // a point this near the sensor's height is not on the ground

/// atan2 to about 1e-5 rad (a minimax polynomial on [0, 1] and the octants): binning only.
double FastAtan2(double y, double x) {
  const double ax = std::abs(x), ay = std::abs(y);
  const double mx = std::max(ax, ay);
  if (mx == 0.0) return 0.0;
  const double a = std::min(ax, ay) / mx, s = a * a;
  double r = ((-0.0464964749 * s + 0.15931422) * s - 0.327622764) * s * a + a;
  if (ay > ax) r = M_PI_2 - r;
  if (x < 0.0) r = M_PI - r;
  return y < 0.0 ? -r : r;
}
/// asin for |z| <= sin(60 degrees) is atan2(z, sqrt(1 - z^2)).
double FastAsin(double z) { return FastAtan2(z, std::sqrt(std::max(0.0, 1.0 - z * z))); }

/// The grid's elevation row (may be outside 0 .. kElBins - 1) and azimuth column of a unit direction.
int ElBin(const Eigen::Vector3d& dir) {
  return static_cast<int>(std::floor((FastAsin(std::clamp(dir.z(), -1.0, 1.0)) - kMinElevation) / kBinRad));
}
int AzBin(const Eigen::Vector3d& dir) {
  return static_cast<int>(std::floor((FastAtan2(dir.y(), dir.x()) + M_PI) / kBinRad)) % kAzBins;
}

}  // namespace

RangeView::RangeView(const std::vector<Eigen::Vector3d>& origins, const std::vector<Eigen::Vector3d>& points_w)
    : origin_(origins.empty() ? Eigen::Vector3d::Zero() : origins[origins.size() / 2]) {
  // A keyscan's points are a few thousand, the grid's bins 172,800: the rays are kept sorted by
  // bin, with the first of each elevation row, rather than a table of every bin.
  struct Binned {
    int el, az;
    Ray ray;
  };
  std::vector<Binned> binned;
  binned.reserve(points_w.size());
  for (size_t i = 0; i < points_w.size() && i < origins.size(); ++i) {
    const Eigen::Vector3d v = points_w[i] - origins[i];
    const double r = v.norm();
    if (r < kMinRange) continue;
    const Eigen::Vector3d dir = (points_w[i] - origin_).normalized();
    const int el = ElBin(dir);
    if (el < 0 || el >= kElBins) continue;
    binned.push_back({el, AzBin(dir),
                      Ray{(origins[i] - origin_).cast<float>(), (v / r).cast<float>(), static_cast<float>(r)}});
  }
  std::stable_sort(binned.begin(), binned.end(),
                   [](const Binned& a, const Binned& b) { return a.el != b.el ? a.el < b.el : a.az < b.az; });
  if (binned.empty()) return;
  el0_ = binned.front().el;
  row_start_.assign(static_cast<size_t>(binned.back().el - el0_ + 2), 0);
  az_.reserve(binned.size());
  rays_.reserve(binned.size());
  for (const Binned& x : binned) {
    ++row_start_[static_cast<size_t>(x.el - el0_) + 1];
    az_.push_back(static_cast<uint16_t>(x.az));
    rays_.push_back(x.ray);
  }
  for (size_t i = 1; i < row_start_.size(); ++i) row_start_[i] += row_start_[i - 1];
  // Most points a view judges have no ray within a bin of theirs (its few thousand rays cover a
  // twentieth of its rows' bins): a bit per bin, set where a ray is in it or beside it, answers
  // those from a few kilobytes.
  near_.assign((row_start_.size() + 1) * kAzBins / 64 + 1, 0);
  for (const Binned& x : binned) {
    for (int de = 0; de <= 2; ++de) {  // rows el0_ - 1 .. (the last + 1), from 0
      for (int da = -1; da <= 1; ++da) {
        const size_t bit = static_cast<size_t>(x.el - el0_ + de) * kAzBins + static_cast<size_t>((x.az + da + kAzBins) % kAzBins);
        near_[bit / 64] |= uint64_t{1} << (bit % 64);
      }
    }
  }
}

bool RangeView::SawThrough(const Eigen::Vector3d& p, const FreeSpaceOptions& o) const {
  const Eigen::Vector3d v = p - origin_;
  const double r_middle = v.norm();
  if (r_middle < kMinRange || r_middle > o.max_range + 1.0) return false;
  const Eigen::Vector3d dir = v / r_middle;
  const int el = ElBin(dir);
  const int rows = static_cast<int>(row_start_.size()) - 1;
  if (el < el0_ - 1 || el > el0_ + rows) return false;  // no ray's row beside p's
  const int az = AzBin(dir);
  const size_t bit = static_cast<size_t>(el - el0_ + 1) * kAzBins + static_cast<size_t>(az);
  if (!(near_[bit / 64] >> (bit % 64) & 1)) return false;  // no ray in p's bin or beside it
  const Eigen::Vector3f q = v.cast<float>();
  // Every ray passing near p (each from its own origin) must have returned from beyond it: one
  // that stopped at it means p was seen there. (With the nearest ray alone, the points near an
  // object's outline as a later view sees it -- a pole's side -- would be free: the rays just
  // outside the outline go on.) The answer does not depend on the order the rays are looked at.
  int through = 0;
  const auto seen_at = [&](const Ray& ray) {
    const Eigen::Vector3f w = q - ray.from;
    const double along = w.dot(ray.dir);
    if (along < kMinRange || along > o.max_range) return false;
    const double offset2 = std::max(0.0, static_cast<double>(w.squaredNorm()) - along * along);
    const double near = o.max_offset + kOffsetPerM * along;
    if (offset2 > near * near) return false;
    const double offset = std::sqrt(offset2);
    // A ray passing `offset` off a point that may be on the ground (below the sensor by
    // `rise`) meets the ground about offset * r / rise farther on; likewise a ceiling above. A
    // point near the sensor's height is on neither. The map and the view may also disagree on
    // the ground's height by the drift (kRegistration) and by the lasers' elevation errors
    // (elevation_error per m), which at grazing angles is metres.
    const double rise = std::abs(static_cast<double>(w.z()));
    const double height = offset + kRegistration + o.elevation_error * along;
    const double grazing = rise < kMinDrop ? 0.0 : height * along / rise;
    if (ray.range <= along + o.margin + o.margin_per_m * along + grazing) return true;
    ++through;
    return false;
  };
  // The rays of azimuth bins lo .. hi of row e (az_ is sorted within a row).
  const auto seen_in = [&](int e, int lo, int hi) {
    if (e < 0 || e >= rows) return false;
    const auto first = az_.begin() + row_start_[static_cast<size_t>(e)];
    const auto last = az_.begin() + row_start_[static_cast<size_t>(e) + 1];
    for (auto it = std::lower_bound(first, last, lo); it != last && *it <= hi; ++it) {
      if (seen_at(rays_[static_cast<size_t>(it - az_.begin())])) return true;
    }
    return false;
  };
  // p's bin and the eight around it; beside column 0 is column 719, and the other way round.
  const int wrapped = az == 0 ? kAzBins - 1 : az == kAzBins - 1 ? 0 : -1;
  for (int e = el - el0_ - 1; e <= el - el0_ + 1; ++e) {
    if (seen_in(e, std::max(0, az - 1), std::min(kAzBins - 1, az + 1))) return false;
    if (wrapped >= 0 && seen_in(e, wrapped, wrapped)) return false;
  }
  return through > 0;
}

bool FreeSpace::Add(int sensor, int64_t t_ns, const std::vector<Eigen::Vector3d>& origins,
                    const std::vector<Eigen::Vector3d>& points_w) {
  if (!Enabled() || sensor < 0) return false;
  if (static_cast<size_t>(sensor) >= sensors_.size()) sensors_.resize(static_cast<size_t>(sensor) + 1);
  Sensor& s = sensors_[static_cast<size_t>(sensor)];
  s.newest = std::make_shared<const RangeView>(origins, points_w);
  s.newest_ns = t_ns;
  newest_ns_ = std::max(newest_ns_, t_ns);
  if (!s.spaced.empty() && static_cast<double>(t_ns - s.spaced.back().t_ns) * 1e-9 < o_.view_interval) return false;
  s.spaced.push_back({t_ns, s.newest});
  while (static_cast<int>(s.spaced.size()) > o_.views) s.spaced.pop_front();
  return true;
}

bool FreeSpace::Free(const Eigen::Vector3d& p, int64_t after_ns, int newest) const {
  for (const Sensor& s : sensors_) {
    if (!s.newest) continue;
    int left = newest > 0 ? newest : std::numeric_limits<int>::max();
    if (s.spaced.back().view != s.newest && s.newest_ns > after_ns) {
      if (s.newest->SawThrough(p, o_)) return true;
      --left;
    }
    for (auto it = s.spaced.rbegin(); it != s.spaced.rend() && left > 0 && it->t_ns > after_ns; ++it, --left) {
      if (it->view->SawThrough(p, o_)) return true;
    }
  }
  return false;
}

std::vector<Eigen::Vector3d> FreeSpace::KeepOccupied(const std::vector<Eigen::Vector3d>& points_w, int64_t after_ns,
                                                     int newest) const {
  if (sensors_.empty()) return points_w;
  std::vector<Eigen::Vector3d> kept;
  kept.reserve(points_w.size());
  for (const Eigen::Vector3d& p : points_w) {
    if (!Free(p, after_ns, newest)) kept.push_back(p);
  }
  return kept;
}

bool FreeSpace::Judged(int64_t t_ns) const {
  return newest_ns_ != kAll && static_cast<double>(newest_ns_ - t_ns) * 1e-9 >= o_.views * o_.view_interval + 0.5;
}

}  // namespace clic::lidar
