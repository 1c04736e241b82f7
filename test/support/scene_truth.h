#pragma once
// Test support: the simulated scene as ground truth for the camera.
#include <Eigen/Geometry>

#include <optional>

#include "clic/sim/simulator.h"
#include "clic/visual/camera_model.h"

namespace clic::test {

/// The scene point seen at pixel uv from camera T_w_c (nullopt: sky, or outside the lens).
inline std::optional<Eigen::Vector3d> SurfacePoint(const sim::Simulator& sim, const visual::CameraModel& model,
                                                   const Eigen::Isometry3d& T_w_c, const Eigen::Vector2d& uv) {
  Eigen::Vector3d f;
  if (!model.Lift(uv, &f)) return std::nullopt;
  sim::Ray ray;
  ray.origin = T_w_c.translation();
  ray.dir = (T_w_c.linear() * f).normalized();
  sim::SurfaceHit hit;
  if (!sim.GetScene().Intersect(ray, 1e-3, 1e4, &hit)) return std::nullopt;
  return ray.origin + hit.t * ray.dir;
}

}  // namespace clic::test
