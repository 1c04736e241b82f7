#pragma once
/// A seeded scene of textured solids over a textured ground (flat or uneven), with a
/// bounding-volume hierarchy for ray casting, objects that move, and the presets of the simulator.
#include <string>
#include <vector>

#include "clic/sim/geometry.h"
#include "clic/sim/texture.h"

namespace clic::sim {

/// A solid that moves: a car or a pedestrian going back and forth along a polyline on the
/// ground at a constant speed, heading along it.
struct Mover {
  Primitive body;  ///< in the mover's frame: x ahead, z up, origin on the ground
  std::vector<Eigen::Vector2d> path;  ///< at least two points
  double speed = 1.0;  ///< m/s
  double start = 0.0;  ///< distance travelled at t = 0 (m; beyond the path's length it is on its way back)
  /// The body where it is at time t (s), standing on `ground`.
  Primitive At(double t, const Terrain& ground) const;
  /// Index the path once (after the path is set).
  void Prepare();
  /// True if p is in the space the body sweeps (within `margin` of it at some time).
  bool Sweeps(const Eigen::Vector3d& p, const Terrain& ground, double margin) const;

 private:
  std::vector<double> arc_;  ///< cumulative length at each path point
};

class Scene {
 public:
  /// Adds a material; returns its index.
  int AddMaterial(const Material& m);
  /// Adds a solid (its material index must exist). Call Build() after the last one.
  void Add(const Primitive& p);
  /// The ground plane z = 0 with a material (-1: no ground).
  void SetGround(int material) { ground_material_ = material; }
  /// Makes the ground uneven; solids standing on it are lengthened down to its lowest point.
  /// Rebuilds the hierarchy.
  void SetTerrain(const Terrain& terrain);
  const Terrain& GetTerrain() const { return terrain_; }
  /// Adds a moving solid (its material must exist); each ray sees it where it is at ray.time.
  void AddMover(Mover m);
  const std::vector<Mover>& Movers() const { return movers_; }
  /// True if some return can be other than static (vegetation or moving objects).
  bool HasLabels() const;
  /// Builds the bounding-volume hierarchy.
  void Build();

  /// Nearest surface along the ray with t in (t_min, t_max). `hint` (optional) is the primitive a
  /// neighbouring ray hit (-1 ground, -2 none): testing it first prunes most of the traversal; on
  /// return it holds this ray's primitive.
  bool Intersect(const Ray& ray, double t_min, double t_max, SurfaceHit* hit, int* hint = nullptr) const;
  /// Nearest surface among the ground and a list of candidate solids sorted by `near` (a lower
  /// bound of their distance along any ray of the bundle); stops once near exceeds the best hit.
  bool IntersectCandidates(const Ray& ray, double t_min, double t_max, const std::vector<int>& ids,
                           const std::vector<double>& near, SurfaceHit* hit) const;
  /// Bounding sphere of solid i (centre, radius).
  const Eigen::Vector4d& BoundingSphere(int i) const { return spheres_[i]; }

  /// Albedo of a hit for a footprint (m).
  double Albedo(const SurfaceHit& hit, double footprint) const;
  const Material& MaterialOf(const SurfaceHit& hit) const;
  /// Distance from p to the nearest static surface (|signed distance|, the ground's measured
  /// vertically, 0 inside vegetation; moving objects not included); for tests.
  double DistanceToSurface(const Eigen::Vector3d& p) const;

  size_t NumPrimitives() const { return prims_.size(); }
  const std::vector<Primitive>& Primitives() const { return prims_; }
  bool HasGround() const { return ground_material_ >= 0; }
  std::string Summary() const;

 private:
  struct Node {
    double lo[3], hi[3];
    int left = -1, right = -1;  // children (internal node)
    int first = 0, count = 0;   // primitive range in order_ (leaf when count > 0)
  };
  int BuildNode(int first, int count, int depth);
  bool IntersectGroundOrMovers(const Ray& ray, double t_min, double t_max, SurfaceHit* hit) const;
  void Label(SurfaceHit* hit) const;

  std::vector<Material> materials_;
  std::vector<Primitive> prims_;
  std::vector<int> order_;
  std::vector<Node> nodes_;
  std::vector<Eigen::Vector4d> spheres_;
  Aabb bounds_;
  int ground_material_ = -1;
  Terrain terrain_;
  std::vector<Mover> movers_;
};

/// kStreets: laid out for the hairpin motion (lanes y = 0 and y = -12), structures that repeat
/// along both lanes for a false-loop test.
/// kTunnel: a straight tunnel along x with sparse features (for the straight motion).
/// kCorridor: an 8 m wide indoor corridor along x with sparse pillars (the drone_straight motion).
/// kHighway: open road along x with guard rails, poles and far buildings (straight at 20 m/s).
enum class ScenePreset { kHall, kCampus, kOpenField, kStreets, kTunnel, kCorridor, kHighway };

struct SceneOptions {
  ScenePreset preset = ScenePreset::kHall;
  uint32_t seed = 1;
  /// Points of the sensor path: no solid comes closer to them than `clearance` (m; the streets
  /// preset applies it, the others their own margins).
  std::vector<Eigen::Vector3d> path;
  double clearance = 2.0;
  /// Open field only: solids stay at least this far (horizontally) from every path point, so a
  /// LiDAR with a shorter range sees only ground while the camera sees the solids far away.
  double open_field_min_distance = 110.0;
  /// Vegetation (> 0): tree crowns are volumes of scatterers with this many leaves per metre of
  /// ray, and hedges line the campus route.
  double vegetation_density = 0.0;
};

/// Builds a preset scene around the path; returns an empty scene and sets *error on bad input.
Scene BuildScene(const SceneOptions& options, std::string* error);

/// Parses "hall", "campus", "open_field", "streets", "tunnel", "corridor", "highway".
bool ParseScenePreset(const std::string& name, ScenePreset* preset);

}  // namespace clic::sim
