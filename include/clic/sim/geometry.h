#pragma once
/// Ray casting against the simulator's analytic primitives: oriented boxes, vertical cylinders,
/// spheres and the ground plane z = 0. Each primitive has exact intersection, surface normal,
/// surface coordinates (metres, for texturing) and a signed distance (for tests).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

namespace clic::sim {

struct Ray {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d dir = Eigen::Vector3d::UnitX();  ///< unit length
};

struct Aabb {
  Eigen::Vector3d min = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d max = Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity());
  void Extend(const Aabb& o) {
    min = min.cwiseMin(o.min);
    max = max.cwiseMax(o.max);
  }
  Eigen::Vector3d Center() const { return 0.5 * (min + max); }
};

/// A surface point found by a ray.
struct SurfaceHit {
  double t = std::numeric_limits<double>::infinity();  ///< distance along the ray (m)
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();   ///< unit, facing the ray origin
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();        ///< surface coordinates (m)
  int face = 0;                                        ///< face index (boxes), for texture variety
  int primitive = -1;                                  ///< index in the scene, -1 = ground
};

enum class Shape { kBox, kCylinder, kSphere };

/// One solid. Box: center, rotation (local -> world), half extents. Cylinder: vertical axis through
/// center, radius, half height. Sphere: center, radius.
struct Primitive {
  Shape shape = Shape::kBox;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d half = Eigen::Vector3d::Ones();
  double radius = 1.0;
  double half_height = 1.0;
  int material = 0;

  Aabb Bounds() const;
  /// Nearest intersection with t in (t_min, t_max); fills hit (except hit->primitive).
  bool Intersect(const Ray& ray, double t_min, double t_max, SurfaceHit* hit) const;
  /// Signed distance from p to the surface (negative inside).
  double SignedDistance(const Eigen::Vector3d& p) const;
};

/// The ground plane z = 0, seen from above.
bool IntersectGround(const Ray& ray, double t_min, double t_max, SurfaceHit* hit);

}  // namespace clic::sim
