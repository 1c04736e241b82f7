#pragma once
/// Ray casting against the simulator's analytic primitives: oriented boxes, vertical cylinders,
/// spheres, the ground (the plane z = 0 or a smooth heightfield) and volumes of scatterers
/// (vegetation). Each primitive has exact intersection, surface normal, surface coordinates
/// (metres, for texturing) and a signed distance (for tests).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace clic::sim {

struct Ray {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d dir = Eigen::Vector3d::UnitX();  ///< unit length
  double time = 0.0;  ///< true time of the ray (s): where the moving objects are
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

/// What a return came from (the ground truth a LiDAR point carries).
enum class HitLabel : uint8_t { kStatic = 0, kVegetation = 1, kMoving = 2 };

/// A surface point found by a ray.
struct SurfaceHit {
  double t = std::numeric_limits<double>::infinity();  ///< distance along the ray (m)
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();   ///< unit, facing the ray origin
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();        ///< surface coordinates (m)
  int face = 0;                                        ///< face index (boxes), for texture variety
  int primitive = -1;                                  ///< index in the scene, -1 = ground
  HitLabel label = HitLabel::kStatic;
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
  /// > 0: not a surface but a volume of scatterers (leaves) with this many per metre of ray on
  /// average: a ray entering it travels an exponentially distributed free path (drawn from the
  /// ray itself, so the same ray always stops at the same place) and returns there if that is
  /// still inside. Boxes and spheres only.
  double scatter_density = 0.0;

  Aabb Bounds() const;
  /// Nearest intersection with t in (t_min, t_max); fills hit (except hit->primitive and label).
  bool Intersect(const Ray& ray, double t_min, double t_max, SurfaceHit* hit) const;
  /// Signed distance from p to the surface (negative inside).
  double SignedDistance(const Eigen::Vector3d& p) const;
};

/// The ground plane z = 0, seen from above.
bool IntersectGround(const Ray& ray, double t_min, double t_max, SurfaceHit* hit);

/// Uneven ground: z = h(x, y), a sum of plane waves (smooth, so a vehicle can follow it).
/// Intersection is exact to 1e-9 m: steps of g(t) / G, where g is the ray's height above the
/// ground and G bounds |g'|, cannot pass the first root; Newton's method finishes it.
class Terrain {
 public:
  struct Wave {
    Eigen::Vector2d k = Eigen::Vector2d::Zero();  ///< wave vector (rad/m)
    double amplitude = 0.0, phase = 0.0;
  };
  Terrain() = default;
  explicit Terrain(std::vector<Wave> waves);
  /// Six waves of wavelengths in [min_wavelength, max_wavelength] and random directions, the
  /// heights within +-amplitude.
  static Terrain Random(double amplitude, double min_wavelength, double max_wavelength, uint64_t seed);

  bool Flat() const { return waves_.empty(); }
  double Height(const Eigen::Vector2d& xy) const;
  Eigen::Vector2d Gradient(const Eigen::Vector2d& xy) const;
  /// Upward unit normal at (x, y).
  Eigen::Vector3d Normal(const Eigen::Vector2d& xy) const;
  double MaxHeight() const { return max_height_; }  ///< bound of |h|
  double MaxSlope() const { return max_slope_; }    ///< bound of |grad h|
  bool Intersect(const Ray& ray, double t_min, double t_max, SurfaceHit* hit) const;

 private:
  std::vector<Wave> waves_;
  double max_height_ = 0.0, max_slope_ = 0.0;
};

}  // namespace clic::sim
