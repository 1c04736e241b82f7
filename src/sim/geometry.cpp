#include "clic/sim/geometry.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>

namespace clic::sim {
namespace {

constexpr double kParallel = 1e-12;

/// Orients n to face the ray origin.
Eigen::Vector3d FacingOrigin(const Eigen::Vector3d& n, const Ray& ray) {
  return n.dot(ray.dir) > 0.0 ? Eigen::Vector3d(-n) : n;
}

bool IntersectBox(const Primitive& b, const Ray& ray, double t_min, double t_max, SurfaceHit* hit) {
  const Eigen::Vector3d o = b.rotation.transpose() * (ray.origin - b.center);
  const Eigen::Vector3d d = b.rotation.transpose() * ray.dir;
  double t_near = -std::numeric_limits<double>::infinity();
  double t_far = std::numeric_limits<double>::infinity();
  int near_axis = 0, far_axis = 0;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d[k]) < kParallel) {
      if (std::abs(o[k]) > b.half[k]) return false;
      continue;
    }
    double t1 = (-b.half[k] - o[k]) / d[k];
    double t2 = (b.half[k] - o[k]) / d[k];
    if (t1 > t2) std::swap(t1, t2);
    if (t1 > t_near) { t_near = t1; near_axis = k; }
    if (t2 < t_far) { t_far = t2; far_axis = k; }
    if (t_near > t_far) return false;
  }
  double t;
  int axis;
  if (t_near > t_min) {
    t = t_near;
    axis = near_axis;
  } else if (t_far > t_min) {  // the origin is inside the box: hit the exit face
    t = t_far;
    axis = far_axis;
  } else {
    return false;
  }
  if (t >= t_max) return false;
  const Eigen::Vector3d p = o + t * d;
  const double side = p[axis] > 0.0 ? 1.0 : -1.0;
  const Eigen::Vector3d n_local = side * Eigen::Vector3d::Unit(axis);
  hit->t = t;
  hit->normal = FacingOrigin(b.rotation * n_local, ray);
  hit->face = 2 * axis + (side > 0.0 ? 1 : 0);
  const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
  hit->uv = Eigen::Vector2d(p[a1] + b.half[a1], p[a2] + b.half[a2]);
  return true;
}

bool IntersectCylinder(const Primitive& c, const Ray& ray, double t_min, double t_max, SurfaceHit* hit) {
  const Eigen::Vector3d o = ray.origin - c.center;
  const Eigen::Vector3d& d = ray.dir;
  double best = t_max;
  bool found = false;
  Eigen::Vector3d best_p, best_n;
  bool best_cap = false;
  const double a = d.x() * d.x() + d.y() * d.y();
  if (a > kParallel) {
    const double b = 2.0 * (o.x() * d.x() + o.y() * d.y());
    const double cc = o.x() * o.x() + o.y() * o.y() - c.radius * c.radius;
    const double disc = b * b - 4.0 * a * cc;
    if (disc >= 0.0) {
      const double s = std::sqrt(disc);
      for (double t : {(-b - s) / (2.0 * a), (-b + s) / (2.0 * a)}) {
        if (t <= t_min || t >= best) continue;
        const Eigen::Vector3d p = o + t * d;
        if (std::abs(p.z()) > c.half_height) continue;
        best = t;
        best_p = p;
        best_n = Eigen::Vector3d(p.x(), p.y(), 0.0) / c.radius;
        best_cap = false;
        found = true;
        break;
      }
    }
  }
  if (std::abs(d.z()) > kParallel) {
    for (double zc : {-c.half_height, c.half_height}) {
      const double t = (zc - o.z()) / d.z();
      if (t <= t_min || t >= best) continue;
      const Eigen::Vector3d p = o + t * d;
      if (p.x() * p.x() + p.y() * p.y() > c.radius * c.radius) continue;
      best = t;
      best_p = p;
      best_n = Eigen::Vector3d(0.0, 0.0, zc > 0.0 ? 1.0 : -1.0);
      best_cap = true;
      found = true;
    }
  }
  if (!found) return false;
  hit->t = best;
  hit->normal = FacingOrigin(best_n, ray);
  hit->face = best_cap ? 1 : 0;
  hit->uv = best_cap ? Eigen::Vector2d(best_p.x(), best_p.y())
                     : Eigen::Vector2d(std::atan2(best_p.y(), best_p.x()) * c.radius, best_p.z() + c.half_height);
  return true;
}

bool IntersectSphere(const Primitive& s, const Ray& ray, double t_min, double t_max, SurfaceHit* hit) {
  const Eigen::Vector3d o = ray.origin - s.center;
  const double b = o.dot(ray.dir);
  const double cc = o.squaredNorm() - s.radius * s.radius;
  const double disc = b * b - cc;
  if (disc < 0.0) return false;
  const double root = std::sqrt(disc);
  double t = -b - root;
  if (t <= t_min) t = -b + root;
  if (t <= t_min || t >= t_max) return false;
  const Eigen::Vector3d p = o + t * ray.dir;
  hit->t = t;
  hit->normal = FacingOrigin(p / s.radius, ray);
  hit->face = 0;
  const double z = std::clamp(p.z() / s.radius, -1.0, 1.0);
  hit->uv = Eigen::Vector2d(std::atan2(p.y(), p.x()) * s.radius, std::asin(z) * s.radius);
  return true;
}

/// The part (t0, t1) of the ray inside a box or a sphere; false if it misses.
bool Chord(const Primitive& p, const Ray& ray, double* t0, double* t1) {
  if (p.shape == Shape::kSphere) {
    const Eigen::Vector3d o = ray.origin - p.center;
    const double b = o.dot(ray.dir), disc = b * b - (o.squaredNorm() - p.radius * p.radius);
    if (disc < 0.0) return false;
    *t0 = -b - std::sqrt(disc);
    *t1 = -b + std::sqrt(disc);
    return true;
  }
  const Eigen::Vector3d o = p.rotation.transpose() * (ray.origin - p.center);
  const Eigen::Vector3d d = p.rotation.transpose() * ray.dir;
  *t0 = -std::numeric_limits<double>::infinity();
  *t1 = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d[k]) < kParallel) {
      if (std::abs(o[k]) > p.half[k]) return false;
      continue;
    }
    double a = (-p.half[k] - o[k]) / d[k], b = (p.half[k] - o[k]) / d[k];
    if (a > b) std::swap(a, b);
    *t0 = std::max(*t0, a);
    *t1 = std::min(*t1, b);
  }
  return *t0 <= *t1;
}

uint64_t Mix(uint64_t h, double v) {
  uint64_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  h ^= bits + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2);
  h ^= h >> 31;
  h *= 0xbf58476d1ce4e5b9ULL;
  return h ^ (h >> 29);
}

/// A volume of scatterers: the free path is drawn from the ray and the volume, a uniform in (0, 1]
/// from a hash of their numbers.
bool IntersectScatter(const Primitive& p, const Ray& ray, double t_min, double t_max, SurfaceHit* hit) {
  double t0, t1;
  if (!Chord(p, ray, &t0, &t1)) return false;
  t0 = std::max(t0, t_min);
  t1 = std::min(t1, t_max);
  if (t0 >= t1) return false;
  uint64_t h = 0x2545f4914f6cdd1dULL;
  for (int k = 0; k < 3; ++k) h = Mix(Mix(Mix(h, ray.origin[k]), ray.dir[k]), p.center[k]);
  const double u = (static_cast<double>(h >> 11) + 1.0) * 0x1.0p-53;  // (0, 1]
  const double t = t0 + -std::log(u) / p.scatter_density;
  if (t >= t1) return false;
  const Eigen::Vector3d x = ray.origin + t * ray.dir;
  hit->t = t;
  // A leaf faces anywhere: its normal is the ray's tilted by up to 60 degrees.
  const Eigen::Vector3d a = ray.dir.unitOrthogonal(), b = ray.dir.cross(a);
  const double phi = 2.0 * M_PI * static_cast<double>((h >> 3) & 0xffff) / 65536.0;
  hit->normal = (-ray.dir + 1.7 * ((h >> 19) & 0xff) / 255.0 * (std::cos(phi) * a + std::sin(phi) * b)).normalized();
  hit->uv = Eigen::Vector2d(x.x() + x.z(), x.y() - x.z());
  hit->face = static_cast<int>((h >> 27) & 7);
  return true;
}

}  // namespace

Aabb Primitive::Bounds() const {
  Aabb box;
  Eigen::Vector3d ext = Eigen::Vector3d::Zero();
  switch (shape) {
    case Shape::kBox: ext = rotation.cwiseAbs() * half; break;
    case Shape::kCylinder: ext = Eigen::Vector3d(radius, radius, half_height); break;
    case Shape::kSphere: ext = Eigen::Vector3d::Constant(radius); break;
  }
  box.min = center - ext;
  box.max = center + ext;
  return box;
}

bool Primitive::Intersect(const Ray& ray, double t_min, double t_max, SurfaceHit* hit) const {
  if (scatter_density > 0.0) return IntersectScatter(*this, ray, t_min, t_max, hit);
  switch (shape) {
    case Shape::kBox: return IntersectBox(*this, ray, t_min, t_max, hit);
    case Shape::kCylinder: return IntersectCylinder(*this, ray, t_min, t_max, hit);
    case Shape::kSphere: return IntersectSphere(*this, ray, t_min, t_max, hit);
  }
  return false;
}

double Primitive::SignedDistance(const Eigen::Vector3d& p) const {
  switch (shape) {
    case Shape::kBox: {
      const Eigen::Vector3d q = (rotation.transpose() * (p - center)).cwiseAbs() - half;
      return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
    }
    case Shape::kCylinder: {
      const Eigen::Vector3d l = p - center;
      const Eigen::Vector2d d(std::hypot(l.x(), l.y()) - radius, std::abs(l.z()) - half_height);
      return std::min(d.maxCoeff(), 0.0) + d.cwiseMax(0.0).norm();
    }
    case Shape::kSphere: return (p - center).norm() - radius;
  }
  return std::numeric_limits<double>::infinity();
}

bool IntersectGround(const Ray& ray, double t_min, double t_max, SurfaceHit* hit) {
  if (std::abs(ray.dir.z()) < kParallel) return false;
  const double t = -ray.origin.z() / ray.dir.z();
  if (t <= t_min || t >= t_max) return false;
  const Eigen::Vector3d p = ray.origin + t * ray.dir;
  hit->t = t;
  hit->normal = FacingOrigin(Eigen::Vector3d::UnitZ(), ray);
  hit->uv = p.head<2>();
  hit->face = 0;
  hit->primitive = -1;
  return true;
}

Terrain::Terrain(std::vector<Wave> waves) : waves_(std::move(waves)) {
  for (const Wave& w : waves_) {
    max_height_ += std::abs(w.amplitude);
    max_slope_ += std::abs(w.amplitude) * w.k.norm();
  }
}

Terrain Terrain::Random(double amplitude, double min_wavelength, double max_wavelength, uint64_t seed) {
  if (amplitude <= 0.0) return Terrain();
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  constexpr int kWaves = 6;
  std::vector<Wave> waves(kWaves);
  double sum = 0.0;
  for (Wave& w : waves) {
    // Log-uniform wavelengths; the longer waves carry more of the height, as on real ground.
    const double lambda = min_wavelength * std::pow(max_wavelength / min_wavelength, u(rng));
    const double dir = 2.0 * M_PI * u(rng);
    w.k = 2.0 * M_PI / lambda * Eigen::Vector2d(std::cos(dir), std::sin(dir));
    w.amplitude = lambda;
    w.phase = 2.0 * M_PI * u(rng);
    sum += lambda;
  }
  for (Wave& w : waves) w.amplitude *= amplitude / sum;
  return Terrain(std::move(waves));
}

double Terrain::Height(const Eigen::Vector2d& xy) const {
  double h = 0.0;
  for (const Wave& w : waves_) h += w.amplitude * std::sin(w.k.dot(xy) + w.phase);
  return h;
}

Eigen::Vector2d Terrain::Gradient(const Eigen::Vector2d& xy) const {
  Eigen::Vector2d g = Eigen::Vector2d::Zero();
  for (const Wave& w : waves_) g += w.amplitude * std::cos(w.k.dot(xy) + w.phase) * w.k;
  return g;
}

Eigen::Vector3d Terrain::Normal(const Eigen::Vector2d& xy) const {
  const Eigen::Vector2d g = Gradient(xy);
  return Eigen::Vector3d(-g.x(), -g.y(), 1.0).normalized();
}

bool Terrain::Intersect(const Ray& ray, double t_min, double t_max, SurfaceHit* hit) const {
  if (Flat()) return IntersectGround(ray, t_min, t_max, hit);
  const Eigen::Vector3d& o = ray.origin;
  const Eigen::Vector3d& d = ray.dir;
  // Only the slab |z| <= max_height_ can hold the ground.
  double t0 = t_min, t1 = t_max;
  if (std::abs(d.z()) < kParallel) {
    if (std::abs(o.z()) > max_height_) return false;
  } else {
    double a = (-max_height_ - o.z()) / d.z(), b = (max_height_ - o.z()) / d.z();
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
  }
  if (t0 >= t1) return false;
  // Along the ray each wave is sin(alpha + beta t): g(t) = o_z + t d_z - sum a sin(alpha + beta t).
  double alpha[16], beta[16], amp[16];
  const int n = static_cast<int>(std::min<size_t>(waves_.size(), 16));
  double bound = std::abs(d.z());  // >= |g'(t)|
  for (int i = 0; i < n; ++i) {
    alpha[i] = waves_[i].k.dot(o.head<2>()) + waves_[i].phase;
    beta[i] = waves_[i].k.dot(d.head<2>());
    amp[i] = waves_[i].amplitude;
    bound += std::abs(amp[i] * beta[i]);
  }
  const auto g = [&](double t, double* slope) {
    double v = o.z() + t * d.z(), s = d.z();
    for (int i = 0; i < n; ++i) {
      const double a = alpha[i] + beta[i] * t;
      v -= amp[i] * std::sin(a);
      s -= amp[i] * beta[i] * std::cos(a);
    }
    *slope = s;
    return v;
  };
  double slope;
  double t = t0, gt = g(t, &slope);
  if (gt < 0.0) return false;  // starting under the ground: it is seen from above only
  // Steps of g / bound cannot pass a crossing. Where the ray descends towards the ground, the
  // Newton step is taken instead when longer, up to kMaxJump: a crossing skipped then would be a
  // dip in and out within a metre, at most curvature * 0.125 m deep (a few millimetres here);
  // a step that lands under the ground brackets the crossing for bisection.
  constexpr double kNear = 1e-9, kMaxJump = 1.0;
  double lo = t;
  bool bracketed = false;
  double hi = t1;
  for (int i = 0; i < 100000 && gt > kNear; ++i) {
    double step = gt / bound;
    if (slope < 0.0) step = std::max(step, std::min(kMaxJump, gt / -slope));
    const double next = t + step;
    if (next >= t1) {
      // The last stretch: a crossing before t1 only if g(t1) < 0.
      double s1;
      if (g(t1, &s1) >= 0.0 || step <= gt / bound) return false;
      hi = t1;
      bracketed = true;
      break;
    }
    double s_next;
    const double g_next = g(next, &s_next);
    if (g_next < 0.0) {
      hi = next;
      bracketed = true;
      break;
    }
    lo = t = next;
    gt = g_next;
    slope = s_next;
  }
  if (bracketed) {  // g(lo) > 0 > g(hi): safeguarded Newton
    t = lo;
    for (int i = 0; i < 100; ++i) {
      double s;
      const double v = g(t, &s);
      if (std::abs(v) < kNear) break;
      if (v > 0.0) lo = t; else hi = t;
      double next = s != 0.0 ? t - v / s : 0.5 * (lo + hi);
      if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
      t = next;
    }
  } else if (gt > kNear) {
    return false;
  }
  if (t <= t_min || t >= t_max) return false;
  const Eigen::Vector3d p = o + t * d;
  hit->t = t;
  hit->normal = FacingOrigin(Normal(p.head<2>()), ray);
  hit->uv = p.head<2>();
  hit->face = 0;
  hit->primitive = -1;
  return true;
}

}  // namespace clic::sim
