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

int ElBin(double el) { return static_cast<int>(std::floor((el - kMinElevation) / kBinRad)); }
int AzBin(double az) { return static_cast<int>(std::floor((az + M_PI) / kBinRad)) % kAzBins; }

}  // namespace

int RangeView::Bin(const Eigen::Vector3d& dir) {
  const int el = ElBin(FastAsin(std::clamp(dir.z(), -1.0, 1.0)));
  if (el < 0 || el >= kElBins) return -1;
  return el * kAzBins + AzBin(FastAtan2(dir.y(), dir.x()));
}

RangeView::RangeView(const std::vector<Eigen::Vector3d>& origins, const std::vector<Eigen::Vector3d>& points_w)
    : origin_(origins.empty() ? Eigen::Vector3d::Zero() : origins[origins.size() / 2]) {
  std::vector<std::pair<int, Ray>> binned;
  binned.reserve(points_w.size());
  for (size_t i = 0; i < points_w.size() && i < origins.size(); ++i) {
    const Eigen::Vector3d v = points_w[i] - origins[i];
    const double r = v.norm();
    if (r < kMinRange) continue;
    const Eigen::Vector3d from_middle = points_w[i] - origin_;
    const int b = Bin(from_middle.normalized());
    if (b >= 0) binned.push_back({b, Ray{(origins[i] - origin_).cast<float>(), (v / r).cast<float>(), static_cast<float>(r)}});
  }
  start_.assign(static_cast<size_t>(kAzBins) * kElBins + 1, 0);
  for (const auto& [b, ray] : binned) ++start_[static_cast<size_t>(b) + 1];
  for (size_t i = 1; i < start_.size(); ++i) start_[i] += start_[i - 1];
  rays_.resize(binned.size());
  std::vector<uint32_t> next(start_.begin(), start_.end() - 1);
  for (const auto& [b, ray] : binned) rays_[next[static_cast<size_t>(b)]++] = ray;
}

bool RangeView::SawThrough(const Eigen::Vector3d& p, const FreeSpaceOptions& o) const {
  const Eigen::Vector3d v = p - origin_;
  const double r_middle = v.norm();
  if (r_middle < kMinRange || r_middle > o.max_range + 1.0) return false;
  const Eigen::Vector3d dir = v / r_middle;
  const int el = ElBin(FastAsin(std::clamp(dir.z(), -1.0, 1.0)));
  const int az = AzBin(FastAtan2(dir.y(), dir.x()));
  const Eigen::Vector3f q = v.cast<float>();
  // Every ray passing near p (each from its own origin) must have returned from beyond it: one
  // that stopped at it means p was seen there. (With the nearest ray alone, the points near an
  // object's outline as a later view sees it -- a pole's side -- would be free: the rays just
  // outside the outline go on.)
  int through = 0;
  for (int e = std::max(0, el - 1); e <= std::min(kElBins - 1, el + 1); ++e) {
    for (int da = -1; da <= 1; ++da) {
      const size_t b = static_cast<size_t>(e) * kAzBins + static_cast<size_t>((az + da + kAzBins) % kAzBins);
      for (uint32_t i = start_[b]; i < start_[b + 1]; ++i) {
        const Ray& ray = rays_[i];
        const Eigen::Vector3f w = q - ray.from;
        const double along = w.dot(ray.dir);
        if (along < kMinRange || along > o.max_range) continue;
        const double offset = std::sqrt(std::max(0.0, static_cast<double>(w.squaredNorm()) - along * along));
        if (offset > o.max_offset + kOffsetPerM * along) continue;
        // A ray passing `offset` off a point that may be on the ground (below the sensor by
        // `rise`) meets the ground about offset * r / rise farther on; likewise a ceiling above. A
        // point near the sensor's height is on neither. The map and the view may also disagree on
        // the ground's height by the drift (kRegistration) and by the lasers' elevation errors
        // (elevation_error per m), which at grazing angles is metres.
        const double rise = std::abs(static_cast<double>(w.z()));
        const double height = offset + kRegistration + o.elevation_error * along;
        const double grazing = rise < kMinDrop ? 0.0 : height * along / rise;
        if (ray.range <= along + o.margin + o.margin_per_m * along + grazing) return false;  // seen at p
        ++through;
      }
    }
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
