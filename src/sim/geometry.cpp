#include "clic/sim/geometry.h"

#include <algorithm>
#include <cmath>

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

}  // namespace clic::sim
