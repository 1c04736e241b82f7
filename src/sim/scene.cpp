#include "clic/sim/scene.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>
#include <sstream>

namespace clic::sim {

// ------------------------------------------------------------------------------------------ Scene

int Scene::AddMaterial(const Material& m) {
  materials_.push_back(m);
  return static_cast<int>(materials_.size()) - 1;
}

void Scene::Add(const Primitive& p) { prims_.push_back(p); }

void Scene::Build() {
  spheres_.clear();
  for (const Primitive& p : prims_) {
    double r = p.radius;
    if (p.shape == Shape::kBox) r = p.half.norm();
    if (p.shape == Shape::kCylinder) r = std::hypot(p.radius, p.half_height);
    spheres_.emplace_back(p.center.x(), p.center.y(), p.center.z(), r);
  }
  order_.resize(prims_.size());
  std::iota(order_.begin(), order_.end(), 0);
  nodes_.clear();
  if (!prims_.empty()) BuildNode(0, static_cast<int>(prims_.size()), 0);
}

namespace {

/// A ray prepared for slab tests: 1/dir with zero components replaced by a huge finite value (no
/// 0 * inf NaN), and origin / dir, so that each slab costs one multiply-subtract.
struct SlabRay {
  explicit SlabRay(const Ray& r) {
    for (int k = 0; k < 3; ++k) {
      const double d = std::abs(r.dir[k]) < 1e-30 ? (r.dir[k] < 0 ? -1e-30 : 1e-30) : r.dir[k];
      inv[k] = 1.0 / d;
      o_inv[k] = r.origin[k] * inv[k];
    }
  }
  double inv[3], o_inv[3];
};

template <typename NodeT>
inline bool HitNode(const NodeT& n, const SlabRay& r, double t_max, double* t_entry) {
  double t0 = 0.0, t1 = t_max;
  for (int k = 0; k < 3; ++k) {
    const double a = n.lo[k] * r.inv[k] - r.o_inv[k];
    const double c = n.hi[k] * r.inv[k] - r.o_inv[k];
    t0 = std::max(t0, std::min(a, c));
    t1 = std::min(t1, std::max(a, c));
  }
  *t_entry = t0;
  return t0 <= t1;
}

double SurfaceArea(const Aabb& b) {
  const Eigen::Vector3d e = (b.max - b.min).cwiseMax(0.0);
  return 2.0 * (e.x() * e.y() + e.y() * e.z() + e.z() * e.x());
}

}  // namespace

/// Top-down build with the surface-area heuristic, evaluated at every split of the primitives
/// sorted by centroid along each axis.
int Scene::BuildNode(int first, int count, int depth) {
  const int index = static_cast<int>(nodes_.size());
  nodes_.emplace_back();
  Aabb box;
  for (int i = first; i < first + count; ++i) box.Extend(prims_[order_[i]].Bounds());
  for (int k = 0; k < 3; ++k) {
    nodes_[index].lo[k] = box.min[k] - 1e-9;
    nodes_[index].hi[k] = box.max[k] + 1e-9;
  }
  if (index == 0) bounds_ = box;
  nodes_[index].first = first;
  nodes_[index].count = count;
  if (count <= 1 || depth > 40) return index;
  const double kTraversal = 1.0, kIntersect = 2.0;
  double best_cost = kIntersect * count;  // cost of a leaf (relative to the parent's area)
  int best_axis = -1, best_split = 0;
  std::vector<double> right_area(count);
  for (int axis = 0; axis < 3; ++axis) {
    std::sort(order_.begin() + first, order_.begin() + first + count, [&](int a, int b) {
      return prims_[a].Bounds().Center()[axis] < prims_[b].Bounds().Center()[axis];
    });
    Aabb acc;
    for (int i = count - 1; i > 0; --i) {
      acc.Extend(prims_[order_[first + i]].Bounds());
      right_area[i] = SurfaceArea(acc);
    }
    acc = Aabb();
    const double parent = std::max(1e-12, SurfaceArea(box));
    for (int i = 1; i < count; ++i) {
      acc.Extend(prims_[order_[first + i - 1]].Bounds());
      const double cost = kTraversal + kIntersect * (SurfaceArea(acc) * i + right_area[i] * (count - i)) / parent;
      if (cost < best_cost) {
        best_cost = cost;
        best_axis = axis;
        best_split = i;
      }
    }
  }
  if (best_axis < 0) return index;  // a leaf is cheapest
  std::sort(order_.begin() + first, order_.begin() + first + count, [&](int a, int b) {
    return prims_[a].Bounds().Center()[best_axis] < prims_[b].Bounds().Center()[best_axis];
  });
  const int left = BuildNode(first, best_split, depth + 1);
  const int right = BuildNode(first + best_split, count - best_split, depth + 1);
  nodes_[index].left = left;
  nodes_[index].right = right;
  nodes_[index].count = 0;
  return index;
}

bool Scene::IntersectGroundOrMovers(const Ray& ray, double t_min, double t_max, SurfaceHit* hit) const {
  bool found = false;
  double best = t_max;
  if (ground_material_ >= 0 && terrain_.Intersect(ray, t_min, best, hit)) {
    best = hit->t;
    found = true;
  }
  SurfaceHit h;
  for (size_t m = 0; m < movers_.size(); ++m) {
    if (movers_[m].At(ray.time, terrain_).Intersect(ray, t_min, best, &h)) {
      h.primitive = static_cast<int>(prims_.size() + m);
      *hit = h;
      best = h.t;
      found = true;
    }
  }
  return found;
}

void Scene::Label(SurfaceHit* hit) const {
  if (hit->primitive >= static_cast<int>(prims_.size())) {
    hit->label = HitLabel::kMoving;
  } else if (hit->primitive >= 0 && prims_[hit->primitive].scatter_density > 0.0) {
    hit->label = HitLabel::kVegetation;
  } else {
    hit->label = HitLabel::kStatic;
  }
}

bool Scene::Intersect(const Ray& ray, double t_min, double t_max, SurfaceHit* hit, int* hint) const {
  bool found = IntersectGroundOrMovers(ray, t_min, t_max, hit);
  double best = found ? hit->t : t_max;
  if (hint && *hint >= 0 && *hint < static_cast<int>(prims_.size()) && prims_[*hint].Intersect(ray, t_min, best, hit)) {
    hit->primitive = *hint;
    best = hit->t;
    found = true;
  }
  if (nodes_.empty()) {
    if (found) Label(hit);
    if (hint) *hint = found ? hit->primitive : -2;
    return found;
  }
  // A ray climbing above every solid (the sky) can stop at the top of the scene.
  if (ray.dir.z() > 1e-9) best = std::min(best, (bounds_.max.z() - ray.origin.z()) / ray.dir.z() + 1e-3);
  const SlabRay slab(ray);
  struct Entry {
    int node;
    double t;
  };
  Entry stack[64];
  int top = 0;
  double t_root;
  if (HitNode(nodes_[0], slab, best, &t_root)) stack[top++] = {0, t_root};
  SurfaceHit h;
  while (top > 0) {
    const Entry e = stack[--top];
    if (e.t > best) continue;  // a nearer hit was found since this node was pushed
    const Node& node = nodes_[e.node];
    if (node.count > 0) {
      for (int i = node.first; i < node.first + node.count; ++i) {
        const int p = order_[i];
        if (prims_[p].Intersect(ray, t_min, best, &h)) {
          h.primitive = p;
          *hit = h;
          best = h.t;
          found = true;
        }
      }
      continue;
    }
    // Push the farther child first so the nearer one is visited first.
    double tl, tr;
    const bool hl = HitNode(nodes_[node.left], slab, best, &tl);
    const bool hr = HitNode(nodes_[node.right], slab, best, &tr);
    if (hl && hr) {
      if (tl < tr) {
        stack[top++] = {node.right, tr};
        stack[top++] = {node.left, tl};
      } else {
        stack[top++] = {node.left, tl};
        stack[top++] = {node.right, tr};
      }
    } else if (hl) {
      stack[top++] = {node.left, tl};
    } else if (hr) {
      stack[top++] = {node.right, tr};
    }
  }
  if (found) Label(hit);
  if (hint) *hint = found ? hit->primitive : -2;
  return found;
}

bool Scene::IntersectCandidates(const Ray& ray, double t_min, double t_max, const std::vector<int>& ids,
                                const std::vector<double>& near, SurfaceHit* hit) const {
  bool found = IntersectGroundOrMovers(ray, t_min, t_max, hit);
  double best = found ? hit->t : t_max;
  SurfaceHit h;
  for (size_t i = 0; i < ids.size() && near[i] < best; ++i) {
    if (prims_[ids[i]].Intersect(ray, t_min, best, &h)) {
      h.primitive = ids[i];
      *hit = h;
      best = h.t;
      found = true;
    }
  }
  if (found) Label(hit);
  return found;
}

const Material& Scene::MaterialOf(const SurfaceHit& hit) const {
  if (hit.primitive < 0) return materials_[ground_material_];
  const size_t i = static_cast<size_t>(hit.primitive);
  return materials_[i < prims_.size() ? prims_[i].material : movers_[i - prims_.size()].body.material];
}

void Scene::SetTerrain(const Terrain& terrain) {
  terrain_ = terrain;
  const double low = terrain.MaxHeight();
  for (Primitive& p : prims_) {
    if (std::abs(p.Bounds().min.z()) > 0.01 || p.scatter_density > 0.0) continue;  // not standing on the ground
    if (p.shape == Shape::kBox && p.rotation.col(2).isApprox(Eigen::Vector3d::UnitZ())) {
      p.half.z() += 0.5 * low;
      p.center.z() -= 0.5 * low;
    } else if (p.shape == Shape::kCylinder) {
      p.half_height += 0.5 * low;
      p.center.z() -= 0.5 * low;
    }
  }
  Build();
}

void Scene::AddMover(Mover m) {
  m.Prepare();
  movers_.push_back(std::move(m));
}

bool Scene::HasLabels() const {
  if (!movers_.empty()) return true;
  for (const Primitive& p : prims_) {
    if (p.scatter_density > 0.0) return true;
  }
  return false;
}

void Mover::Prepare() {
  arc_.assign(1, 0.0);
  for (size_t i = 1; i < path.size(); ++i) arc_.push_back(arc_.back() + (path[i] - path[i - 1]).norm());
}

bool Mover::Sweeps(const Eigen::Vector3d& p, const Terrain& ground, double margin) const {
  const Aabb b = body.Bounds();  // in its frame: x ahead, the half width is |y|
  const double h = p.z() - (ground.Flat() ? 0.0 : ground.Height(p.head<2>()));
  if (h < b.min.z() - margin || h > b.max.z() + margin) return false;
  const double half_width = std::max(std::abs(b.min.y()), std::abs(b.max.y())) + margin;
  const double half_length = std::max(std::abs(b.min.x()), std::abs(b.max.x())) + margin;
  const Eigen::Vector2d q = p.head<2>();
  for (size_t i = 0; i + 1 < path.size(); ++i) {
    const Eigen::Vector2d a = path[i], d = path[i + 1] - a;
    const double len = d.norm();
    if (len < 1e-9) continue;
    const Eigen::Vector2d u = d / len;
    const double along = (q - a).dot(u), across = std::abs(u.x() * (q - a).y() - u.y() * (q - a).x());
    if (across <= half_width && along >= -half_length && along <= len + half_length) return true;
  }
  return false;
}

Primitive Mover::At(double t, const Terrain& ground) const {
  const double length = arc_.back();
  double s = std::fmod(start + speed * t, 2.0 * length);
  if (s < 0.0) s += 2.0 * length;
  const bool back = s > length;
  if (back) s = 2.0 * length - s;
  const size_t i = std::min<size_t>(arc_.size() - 2, std::upper_bound(arc_.begin(), arc_.end(), s) - arc_.begin() - 1);
  const double seg = std::max(1e-9, arc_[i + 1] - arc_[i]);
  const Eigen::Vector2d dir = (path[i + 1] - path[i]) / seg;
  const Eigen::Vector2d xy = path[i] + (s - arc_[i]) * dir;
  const double yaw = std::atan2(back ? -dir.y() : dir.y(), back ? -dir.x() : dir.x());
  const Eigen::Matrix3d R = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  Primitive p = body;
  p.center = Eigen::Vector3d(xy.x(), xy.y(), ground.Flat() ? 0.0 : ground.Height(xy)) + R * body.center;
  p.rotation = R * body.rotation;
  return p;
}

double Scene::Albedo(const SurfaceHit& hit, double footprint) const {
  return sim::Albedo(MaterialOf(hit), hit.uv, hit.face, footprint);
}

double Scene::DistanceToSurface(const Eigen::Vector3d& p) const {
  double d = ground_material_ >= 0 ? std::abs(p.z() - (terrain_.Flat() ? 0.0 : terrain_.Height(p.head<2>())))
                                   : std::numeric_limits<double>::infinity();
  for (const Primitive& prim : prims_) {
    const double sd = prim.SignedDistance(p);
    d = std::min(d, prim.scatter_density > 0.0 ? std::max(0.0, sd) : std::abs(sd));  // leaves fill their volume
  }
  return d;
}

std::string Scene::Summary() const {
  int boxes = 0, cylinders = 0, spheres = 0;
  for (const Primitive& p : prims_) {
    boxes += p.shape == Shape::kBox;
    cylinders += p.shape == Shape::kCylinder;
    spheres += p.shape == Shape::kSphere;
  }
  std::ostringstream os;
  os << prims_.size() << " solids (" << boxes << " boxes, " << cylinders << " cylinders, " << spheres
     << " spheres)" << (HasGround() ? (terrain_.Flat() ? " over a ground plane" : " over uneven ground") : "");
  if (!movers_.empty()) os << ", " << movers_.size() << " moving";
  return os.str();
}

// ---------------------------------------------------------------------------------------- presets
namespace {

/// Random placement helper: keeps solids clear of the path.
class Builder {
 public:
  Builder(const SceneOptions& o, Scene* scene) : o_(o), scene_(scene), rng_(o.seed * 2654435761U + 17U) {}

  double Uniform(double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng_); }
  uint32_t Seed() { return static_cast<uint32_t>(rng_()); }

  int NewMaterial(double base, double cell_contrast, double cell_size, double noise_contrast, double noise_scale) {
    Material m;
    m.seed = Seed();
    m.base = base;
    m.cell_contrast = cell_contrast;
    m.cell_size = cell_size;
    m.noise_contrast = noise_contrast;
    m.noise_scale = noise_scale;
    m.lidar_reflectivity = Uniform(0.6, 1.4);
    return scene_->AddMaterial(m);
  }

  /// Adds p if it keeps the clearance to the path (and, if min_horizontal > 0, that horizontal
  /// distance to every path point). An `exclusive` solid must not overlap earlier exclusive ones
  /// (their bounding boxes, 5 cm apart): overlapping boxes would share coplanar faces, whose
  /// z-fighting makes the texture flicker between frames. Returns false if rejected.
  bool TryAdd(const Primitive& p, double clearance, double min_horizontal = 0.0, bool exclusive = false) {
    for (const Eigen::Vector3d& q : o_.path) {
      if (p.SignedDistance(q) < clearance) return false;
      if (min_horizontal > 0.0 && (p.center - q).head<2>().norm() < min_horizontal) return false;
    }
    const Aabb box = p.Bounds();
    if (exclusive) {
      for (const Aabb& other : exclusive_) {
        if ((box.min.array() < other.max.array() + 0.05).all() && (other.min.array() < box.max.array() + 0.05).all()) {
          return false;
        }
      }
      exclusive_.push_back(box);
    }
    scene_->Add(p);
    return true;
  }

  Primitive Box(const Eigen::Vector3d& center, const Eigen::Vector3d& half, double yaw, int material) {
    Primitive p;
    p.shape = Shape::kBox;
    p.center = center;
    p.half = half;
    p.rotation = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    p.material = material;
    return p;
  }
  Primitive Cylinder(const Eigen::Vector3d& center, double radius, double half_height, int material) {
    Primitive p;
    p.shape = Shape::kCylinder;
    p.center = center;
    p.radius = radius;
    p.half_height = half_height;
    p.material = material;
    return p;
  }
  Primitive Sphere(const Eigen::Vector3d& center, double radius, int material) {
    Primitive p;
    p.shape = Shape::kSphere;
    p.center = center;
    p.radius = radius;
    p.material = material;
    return p;
  }

  /// A tree: trunk and crown, both clear of the path.
  void Tree(const Eigen::Vector2d& xy, double clearance, double min_horizontal) {
    const double trunk_h = Uniform(2.0, 4.5), trunk_r = Uniform(0.12, 0.35), crown_r = Uniform(1.4, 3.2);
    const int bark = NewMaterial(Uniform(0.25, 0.4), 0.3, 0.15, 0.2, 0.05);
    const int leaves = NewMaterial(Uniform(0.3, 0.5), 0.35, 0.35, 0.3, 0.1);
    const Primitive trunk = Cylinder(Eigen::Vector3d(xy.x(), xy.y(), 0.5 * trunk_h), trunk_r, 0.5 * trunk_h, bark);
    Primitive crown = Sphere(Eigen::Vector3d(xy.x(), xy.y(), trunk_h + 0.7 * crown_r), crown_r, leaves);
    crown.scatter_density = o_.vegetation_density;
    if (TryAdd(trunk, clearance, min_horizontal)) TryAdd(crown, clearance, min_horizontal);
  }

  /// Path bounding box in the horizontal plane.
  void PathBounds(Eigen::Vector2d* lo, Eigen::Vector2d* hi, double* z_max) const {
    *lo = Eigen::Vector2d::Constant(1e9);
    *hi = Eigen::Vector2d::Constant(-1e9);
    *z_max = 0.0;
    for (const Eigen::Vector3d& q : o_.path) {
      *lo = lo->cwiseMin(q.head<2>());
      *hi = hi->cwiseMax(q.head<2>());
      *z_max = std::max(*z_max, q.z());
    }
  }
  /// A random path point (for placing objects near the route).
  Eigen::Vector3d PathPoint() {
    return o_.path[std::uniform_int_distribution<size_t>(0, o_.path.size() - 1)(rng_)];
  }

  /// Vegetation on: n hedges (volumes of leaves, 0.8-1.4 m tall, 3-8 m long) beside the route,
  /// 3-6 m from it and along it.
  void Hedges(int n) {
    if (o_.vegetation_density <= 0.0 || o_.path.size() < 2) return;
    const int leaves = NewMaterial(0.35, 0.35, 0.3, 0.3, 0.08);
    for (int i = 0; i < n; ++i) {
      const size_t k = std::uniform_int_distribution<size_t>(0, o_.path.size() - 2)(rng_);
      const Eigen::Vector2d q = o_.path[k].head<2>(), ahead = o_.path[k + 1].head<2>() - q;
      if (ahead.norm() < 1e-6) continue;
      const Eigen::Vector2d along = ahead.normalized(), side(-along.y(), along.x());
      const double dist = Uniform(3.0, 6.0) * (Uniform(0.0, 1.0) < 0.5 ? -1.0 : 1.0);
      const Eigen::Vector3d h(Uniform(1.5, 4.0), Uniform(0.4, 0.6), Uniform(0.4, 0.7));
      const Eigen::Vector2d c = q + dist * side;
      Primitive hedge = Box(Eigen::Vector3d(c.x(), c.y(), h.z()), h, std::atan2(along.y(), along.x()), leaves);
      hedge.scatter_density = o_.vegetation_density;
      TryAdd(hedge, 2.0);
    }
  }

 private:
  const SceneOptions& o_;
  Scene* scene_;
  std::mt19937 rng_;
  std::vector<Aabb> exclusive_;
};

/// Indoor hall: floor, walls and ceiling around the path, pillars, boxes, shelves, ceiling beams.
void BuildHall(Builder& b, Scene* scene) {
  Eigen::Vector2d lo, hi;
  double z_max;
  b.PathBounds(&lo, &hi, &z_max);
  const Eigen::Vector2d center = 0.5 * (lo + hi);
  const Eigen::Vector2d half = (0.5 * (hi - lo)).cwiseMax(Eigen::Vector2d(12.0, 7.0)) + Eigen::Vector2d(6.0, 6.0);
  const double height = std::max(8.0, z_max + 3.0);
  scene->SetGround(b.NewMaterial(0.45, 0.25, 0.6, 0.15, 0.1));
  const double th = 0.3;
  const int wall = b.NewMaterial(0.55, 0.35, 0.8, 0.15, 0.15);
  const int wall2 = b.NewMaterial(0.5, 0.4, 0.5, 0.15, 0.1);
  const Eigen::Vector3d c3(center.x(), center.y(), 0.5 * height);
  b.TryAdd(b.Box(c3 + Eigen::Vector3d(half.x() + th, 0, 0), Eigen::Vector3d(th, half.y() + 2 * th, 0.5 * height), 0, wall), 0.5);
  b.TryAdd(b.Box(c3 - Eigen::Vector3d(half.x() + th, 0, 0), Eigen::Vector3d(th, half.y() + 2 * th, 0.5 * height), 0, wall2), 0.5);
  b.TryAdd(b.Box(c3 + Eigen::Vector3d(0, half.y() + th, 0), Eigen::Vector3d(half.x(), th, 0.5 * height), 0, wall2), 0.5);
  b.TryAdd(b.Box(c3 - Eigen::Vector3d(0, half.y() + th, 0), Eigen::Vector3d(half.x(), th, 0.5 * height), 0, wall), 0.5);
  b.TryAdd(b.Box(Eigen::Vector3d(center.x(), center.y(), height + th), Eigen::Vector3d(half.x(), half.y(), th), 0,
                 b.NewMaterial(0.6, 0.2, 1.2, 0.1, 0.3)), 0.5);
  // Pillars on a jittered grid.
  for (double x = lo.x() - 4.0; x <= hi.x() + 4.0; x += 7.0) {
    for (double y = lo.y() - 4.0; y <= hi.y() + 4.0; y += 7.0) {
      const Eigen::Vector3d p(x + b.Uniform(-1.5, 1.5), y + b.Uniform(-1.5, 1.5), 0.5 * height);
      b.TryAdd(b.Cylinder(p, b.Uniform(0.25, 0.45), 0.5 * height, b.NewMaterial(0.5, 0.35, 0.4, 0.1, 0.1)), 1.2);
    }
  }
  // Boxes on the floor, crates stacked, shelves along the walls, beams under the ceiling.
  for (int i = 0; i < 45; ++i) {
    const Eigen::Vector3d h(b.Uniform(0.2, 1.3), b.Uniform(0.2, 1.3), b.Uniform(0.2, 1.2));
    const Eigen::Vector3d p(center.x() + b.Uniform(-half.x(), half.x()), center.y() + b.Uniform(-half.y(), half.y()), h.z());
    b.TryAdd(b.Box(p, h, b.Uniform(0, M_PI), b.NewMaterial(b.Uniform(0.3, 0.7), 0.4, b.Uniform(0.15, 0.5), 0.15, 0.08)), 1.2,
             0.0, true);
  }
  for (int i = 0; i < 10; ++i) {
    const bool along_x = i % 2 == 0;
    const double len = b.Uniform(2.0, 5.0), hgt = b.Uniform(1.0, 2.2);
    const double sign = (i / 2) % 2 == 0 ? 1.0 : -1.0;
    Eigen::Vector3d p(center.x() + b.Uniform(-0.8, 0.8) * half.x(), center.y() + b.Uniform(-0.8, 0.8) * half.y(), hgt);
    const double inset = b.Uniform(0.5, 1.0);
    if (along_x) p.y() = center.y() + sign * (half.y() - inset); else p.x() = center.x() + sign * (half.x() - inset);
    const Eigen::Vector3d h = along_x ? Eigen::Vector3d(len, 0.5, hgt) : Eigen::Vector3d(0.5, len, hgt);
    b.TryAdd(b.Box(p, h, 0.0, b.NewMaterial(b.Uniform(0.35, 0.65), 0.45, 0.3, 0.1, 0.08)), 1.2, 0.0, true);
  }
  for (double x = lo.x() - 4.0; x <= hi.x() + 4.0; x += 6.0) {
    b.TryAdd(b.Box(Eigen::Vector3d(x, center.y(), height - 0.4), Eigen::Vector3d(0.2, half.y(), 0.4), 0.0,
                   b.NewMaterial(0.4, 0.3, 0.6, 0.1, 0.2)), 1.0);
  }
}

/// Outdoor campus: buildings, trees, poles, walls and parked cars, dense along the route.
void BuildCampus(Builder& b, Scene* scene) {
  scene->SetGround(b.NewMaterial(0.4, 0.2, 1.0, 0.2, 0.15));
  for (int i = 0; i < 40; ++i) {
    const Eigen::Vector3d q = b.PathPoint();
    const double ang = b.Uniform(0, 2 * M_PI), dist = b.Uniform(10.0, 45.0);
    const Eigen::Vector3d h(b.Uniform(4.0, 15.0), b.Uniform(4.0, 15.0), b.Uniform(3.0, 12.0));
    const Eigen::Vector3d p(q.x() + dist * std::cos(ang), q.y() + dist * std::sin(ang), h.z());
    b.TryAdd(b.Box(p, h, b.Uniform(0, M_PI), b.NewMaterial(b.Uniform(0.35, 0.7), 0.4, b.Uniform(0.8, 2.0), 0.12, 0.3)), 3.0,
             0.0, true);
  }
  for (int i = 0; i < 140; ++i) {
    const Eigen::Vector3d q = b.PathPoint();
    const double ang = b.Uniform(0, 2 * M_PI), dist = b.Uniform(3.5, 25.0);
    b.Tree(Eigen::Vector2d(q.x() + dist * std::cos(ang), q.y() + dist * std::sin(ang)), 2.5, 0.0);
  }
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector3d q = b.PathPoint();
    const double ang = b.Uniform(0, 2 * M_PI), dist = b.Uniform(3.0, 15.0);
    const Eigen::Vector3d p(q.x() + dist * std::cos(ang), q.y() + dist * std::sin(ang), 2.5);
    b.TryAdd(b.Cylinder(p, 0.1, 2.5, b.NewMaterial(0.5, 0.3, 0.3, 0.1, 0.05)), 2.0);
  }
  for (int i = 0; i < 40; ++i) {
    const Eigen::Vector3d q = b.PathPoint();
    const double ang = b.Uniform(0, 2 * M_PI), dist = b.Uniform(4.0, 20.0);
    const bool car = i % 2 == 0;
    const Eigen::Vector3d h = car ? Eigen::Vector3d(2.2, 0.9, 0.75) : Eigen::Vector3d(b.Uniform(2.5, 8.0), 0.15, b.Uniform(0.4, 1.0));
    const Eigen::Vector3d p(q.x() + dist * std::cos(ang), q.y() + dist * std::sin(ang), h.z());
    b.TryAdd(b.Box(p, h, b.Uniform(0, M_PI), b.NewMaterial(b.Uniform(0.3, 0.7), 0.4, car ? 0.4 : 0.3, 0.1, 0.05)), 2.5,
             0.0, true);
  }
  b.Hedges(30);
}

/// Open field: only ground near the path; buildings and trees far away (beyond the LiDAR range).
void BuildOpenField(Builder& b, Scene* scene, double min_distance) {
  scene->SetGround(b.NewMaterial(0.4, 0.3, 0.5, 0.3, 0.12));
  Eigen::Vector2d lo, hi;
  double z_max;
  b.PathBounds(&lo, &hi, &z_max);
  const Eigen::Vector2d center = 0.5 * (lo + hi);
  const double r0 = min_distance + 0.5 * (hi - lo).norm();
  for (int i = 0; i < 60; ++i) {
    const double ang = b.Uniform(0, 2 * M_PI), dist = b.Uniform(r0, r0 + 90.0);
    const Eigen::Vector3d h(b.Uniform(6.0, 25.0), b.Uniform(6.0, 25.0), b.Uniform(6.0, 22.0));
    const Eigen::Vector3d p(center.x() + dist * std::cos(ang), center.y() + dist * std::sin(ang), h.z());
    b.TryAdd(b.Box(p, h, b.Uniform(0, M_PI), b.NewMaterial(b.Uniform(0.3, 0.75), 0.45, b.Uniform(2.0, 4.0), 0.15, 1.0)),
             5.0, min_distance, true);
  }
  for (int i = 0; i < 120; ++i) {
    const double ang = b.Uniform(0, 2 * M_PI), dist = b.Uniform(r0, r0 + 60.0);
    b.Tree(Eigen::Vector2d(center.x() + dist * std::cos(ang), center.y() + dist * std::sin(ang)), 5.0, min_distance);
  }
}

/// Streets for the hairpin motion (lanes y = 0 out and y = -12 back): a false loop, the return
/// lane passing 12 m from the first one between structures that look alike. A thin wall at y = -6
/// between the lanes stops 8 m before the U-turn; identical buildings every 16 m at y = 11 and
/// y = -23 and identical poles every 8 m at y = 4 and y = -16, one material each, so the places
/// of one lane resemble one another and those of the other lane. Along x the streets start 15 m
/// before the path and run to the U-turn, which reaches 7.5 m past the lanes' end.
void BuildStreets(Builder& b, Scene* scene, double clearance) {
  Eigen::Vector2d lo, hi;
  double z_max;
  b.PathBounds(&lo, &hi, &z_max);
  const double x0 = lo.x() - 15.0, lane_end = hi.x() - 7.5;
  scene->SetGround(b.NewMaterial(0.4, 0.2, 1.0, 0.2, 0.15));
  const double wall_end = lane_end - 8.0;
  if (wall_end > x0) {
    b.TryAdd(b.Box(Eigen::Vector3d(0.5 * (x0 + wall_end), -6.0, 1.5), Eigen::Vector3d(0.5 * (wall_end - x0), 0.15, 1.5),
                   0.0, b.NewMaterial(0.55, 0.35, 0.6, 0.15, 0.15)),
             clearance);
  }
  const int facade = b.NewMaterial(0.5, 0.4, 1.2, 0.12, 0.3);
  for (int i = 0; x0 + 16.0 * i <= lane_end + 10.0; ++i) {
    for (const double y : {11.0, -23.0}) {
      b.TryAdd(b.Box(Eigen::Vector3d(x0 + 16.0 * i, y, 3.0), Eigen::Vector3d(4.0, 4.0, 3.0), 0.0, facade), clearance);
    }
  }
  const int metal = b.NewMaterial(0.5, 0.3, 0.3, 0.1, 0.05);
  for (int i = 0; x0 + 8.0 * i <= lane_end + 10.0; ++i) {
    for (const double y : {4.0, -16.0}) {
      b.TryAdd(b.Cylinder(Eigen::Vector3d(x0 + 8.0 * i, y, 1.5), 0.1, 1.5, metal), clearance);
    }
  }
}

/// The texture of a surface: base, cell contrast, cell size, noise contrast, noise scale.
struct Look {
  double base, cell_contrast, cell_size, noise_contrast, noise_scale;
};

/// A tube of constant cross-section along x over [x0, x1], centred on y = yc: a wall each side of
/// [yc - half_width, yc + half_width] and a ceiling at `height`, th thick (the ground is the
/// floor). Materials drawn in order: the +y wall's, the -y wall's, the ceiling's.
void AddTube(Builder& b, double x0, double x1, double yc, double half_width, double height, double th, const Look& wall,
             const Look& ceiling, double clearance) {
  const Eigen::Vector3d center(0.5 * (x0 + x1), yc, 0.5 * height);
  const Eigen::Vector3d wall_half(0.5 * (x1 - x0), th, 0.5 * height);
  for (const double side : {1.0, -1.0}) {
    b.TryAdd(b.Box(center + Eigen::Vector3d(0, side * (half_width + th), 0), wall_half, 0.0,
                   b.NewMaterial(wall.base, wall.cell_contrast, wall.cell_size, wall.noise_contrast, wall.noise_scale)),
             clearance);
  }
  b.TryAdd(b.Box(Eigen::Vector3d(center.x(), yc, height + th), Eigen::Vector3d(wall_half.x(), half_width + 2 * th, th), 0.0,
                 b.NewMaterial(ceiling.base, ceiling.cell_contrast, ceiling.cell_size, ceiling.noise_contrast,
                               ceiling.noise_scale)),
           clearance);
}

/// Boxes of half extents `half` standing against the walls of a tube (AddTube), alternating sides,
/// the first within `gap_min` of x0 and then every gap_min-gap_max m to x1; each its own grey.
void AddAgainstWalls(Builder& b, double x0, double x1, double yc, double half_width, double gap_min, double gap_max,
                     const Eigen::Vector3d& half, double cell_size, double clearance) {
  double side = 1.0;
  for (double x = x0 + b.Uniform(0.0, gap_min); x < x1; x += b.Uniform(gap_min, gap_max), side = -side) {
    b.TryAdd(b.Box(Eigen::Vector3d(x, yc + side * (half_width - half.y()), half.z()), half, 0.0,
                   b.NewMaterial(b.Uniform(0.3, 0.7), 0.4, cell_size, 0.1, 0.05)),
             clearance);
  }
}

/// A straight tunnel along x around the path (a vehicle's straight drive): 10 m wide, 6 m high,
/// constant cross-section, open at both ends 200 m past the path (beyond a LiDAR's range), and a
/// few sparse features: a cabinet against a wall every 30-45 m, alternating sides. Along its
/// axis a LiDAR sees only those.
void BuildTunnel(Builder& b, Scene* scene) {
  Eigen::Vector2d lo, hi;
  double z_max;
  b.PathBounds(&lo, &hi, &z_max);
  const double x0 = lo.x() - 200.0, x1 = hi.x() + 200.0, yc = 0.5 * (lo.y() + hi.y());
  const double half_width = 5.0, height = 6.0, th = 0.3;
  scene->SetGround(b.NewMaterial(0.35, 0.25, 0.7, 0.2, 0.1));
  AddTube(b, x0, x1, yc, half_width, height, th, {0.5, 0.35, 0.9, 0.15, 0.2}, {0.45, 0.2, 1.5, 0.1, 0.3}, 1.0);
  AddAgainstWalls(b, x0, x1, yc, half_width, 30.0, 45.0, Eigen::Vector3d(0.5, 0.25, 0.6), 0.2, 1.0);
}

/// An indoor corridor along x around the path (a drone's flight along it): 8 m wide, 3.5 m high,
/// constant cross-section, open at both ends 150 m past the path (beyond a 16-beam Ouster's useful
/// range along it), textured walls for the camera, and sparse structure: a pillar against a wall
/// every 12-20 m (alternating sides) and a door frame every 25-40 m. Along its axis a LiDAR sees
/// only those.
void BuildCorridor(Builder& b, Scene* scene) {
  Eigen::Vector2d lo, hi;
  double z_max;
  b.PathBounds(&lo, &hi, &z_max);
  const double x0 = lo.x() - 150.0, x1 = hi.x() + 150.0, yc = 0.5 * (lo.y() + hi.y());
  const double half_width = 4.0, height = 3.5, th = 0.2;
  scene->SetGround(b.NewMaterial(0.45, 0.3, 0.6, 0.2, 0.1));
  AddTube(b, x0, x1, yc, half_width, height, th, {0.55, 0.35, 0.8, 0.15, 0.15}, {0.6, 0.25, 1.2, 0.1, 0.3}, 0.5);
  AddAgainstWalls(b, x0, x1, yc, half_width, 12.0, 20.0, Eigen::Vector3d(0.25, 0.2, 0.5 * height), 0.3, 0.8);
  for (double x = x0 + b.Uniform(0.0, 25.0); x < x1; x += b.Uniform(25.0, 40.0)) {
    const int frame = b.NewMaterial(b.Uniform(0.25, 0.6), 0.2, 0.2, 0.1, 0.05);
    const double s = b.Uniform(0.0, 1.0) < 0.5 ? 1.0 : -1.0;
    for (const double dx : {-0.55, 0.55}) {  // the two jambs of a 1 m door, 8 cm proud of the wall
      b.TryAdd(b.Box(Eigen::Vector3d(x + dx, yc + s * (half_width - 0.04), 1.05), Eigen::Vector3d(0.05, 0.04, 1.05), 0.0,
                     frame),
               0.8);
    }
  }
}

/// A highway along x around the path (a vehicle at 20 m/s): open ground, and sparse roadside
/// structure: a guard rail each side 6 m from the lane (long, parallel to the travel), a light
/// pole every 40-60 m, a sign gantry every 300-500 m, a few buildings and tree rows 25-60 m off
/// the road.
void BuildHighway(Builder& b, Scene* scene) {
  Eigen::Vector2d lo, hi;
  double z_max;
  b.PathBounds(&lo, &hi, &z_max);
  const double x0 = lo.x() - 120.0, x1 = hi.x() + 120.0, yc = 0.5 * (lo.y() + hi.y());
  scene->SetGround(b.NewMaterial(0.3, 0.2, 1.5, 0.2, 0.2));
  const int rail = b.NewMaterial(0.6, 0.2, 2.0, 0.1, 0.1);
  for (const double side : {1.0, -1.0}) {
    b.TryAdd(b.Box(Eigen::Vector3d(0.5 * (x0 + x1), yc + side * 6.0, 0.55), Eigen::Vector3d(0.5 * (x1 - x0), 0.05, 0.2),
                   0.0, rail),
             1.0);
  }
  const int metal = b.NewMaterial(0.5, 0.3, 0.3, 0.1, 0.05);
  for (double x = x0 + b.Uniform(0.0, 40.0); x < x1; x += b.Uniform(40.0, 60.0)) {
    for (const double side : {1.0, -1.0}) {
      b.TryAdd(b.Cylinder(Eigen::Vector3d(x + b.Uniform(-3.0, 3.0), yc + side * 7.0, 4.0), 0.12, 4.0, metal), 1.0);
    }
  }
  for (double x = x0 + b.Uniform(50.0, 300.0); x < x1; x += b.Uniform(300.0, 500.0)) {
    for (const double side : {1.0, -1.0}) {
      b.TryAdd(b.Cylinder(Eigen::Vector3d(x, yc + side * 7.5, 3.0), 0.2, 3.0, metal), 1.0);
    }
    b.TryAdd(b.Box(Eigen::Vector3d(x, yc, 6.5), Eigen::Vector3d(0.4, 7.5, 0.6), 0.0, b.NewMaterial(0.6, 0.5, 0.5, 0.1, 0.1)),
             1.0);
  }
  for (double x = x0; x < x1; x += b.Uniform(30.0, 90.0)) {
    const double side = b.Uniform(0.0, 1.0) < 0.5 ? 1.0 : -1.0;
    if (b.Uniform(0.0, 1.0) < 0.5) {
      const Eigen::Vector3d h(b.Uniform(5.0, 15.0), b.Uniform(4.0, 10.0), b.Uniform(3.0, 10.0));
      b.TryAdd(b.Box(Eigen::Vector3d(x, yc + side * (b.Uniform(25.0, 60.0) + h.y()), h.z()), h, b.Uniform(-0.3, 0.3),
                     b.NewMaterial(b.Uniform(0.3, 0.75), 0.45, b.Uniform(1.0, 3.0), 0.15, 0.5)),
               5.0, 0.0, true);
    } else {
      for (int k = 0; k < 4; ++k) b.Tree(Eigen::Vector2d(x + 8.0 * k, yc + side * b.Uniform(20.0, 40.0)), 5.0, 0.0);
    }
  }
}

}  // namespace

bool ParseScenePreset(const std::string& name, ScenePreset* preset) {
  if (name == "hall") *preset = ScenePreset::kHall;
  else if (name == "campus") *preset = ScenePreset::kCampus;
  else if (name == "open_field") *preset = ScenePreset::kOpenField;
  else if (name == "streets") *preset = ScenePreset::kStreets;
  else if (name == "tunnel") *preset = ScenePreset::kTunnel;
  else if (name == "corridor") *preset = ScenePreset::kCorridor;
  else if (name == "highway") *preset = ScenePreset::kHighway;
  else return false;
  return true;
}

Scene BuildScene(const SceneOptions& options, std::string* error) {
  Scene scene;
  if (options.path.empty()) {
    if (error) *error = "scene: the path is empty (the scene is built around the sensor path)";
    return scene;
  }
  Builder b(options, &scene);
  switch (options.preset) {
    case ScenePreset::kHall: BuildHall(b, &scene); break;
    case ScenePreset::kCampus: BuildCampus(b, &scene); break;
    case ScenePreset::kOpenField: BuildOpenField(b, &scene, options.open_field_min_distance); break;
    case ScenePreset::kStreets: BuildStreets(b, &scene, options.clearance); break;
    case ScenePreset::kTunnel: BuildTunnel(b, &scene); break;
    case ScenePreset::kCorridor: BuildCorridor(b, &scene); break;
    case ScenePreset::kHighway: BuildHighway(b, &scene); break;
  }
  scene.Build();
  return scene;
}

}  // namespace clic::sim
