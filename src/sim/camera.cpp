#include <algorithm>
#include <cmath>

#include "clic/common/assert.h"
#include "clic/common/time.h"
#include "clic/sim/sensors.h"

namespace clic::sim {
namespace {

const Eigen::Vector3d kSun = Eigen::Vector3d(0.4, 0.3, 0.85).normalized();
constexpr double kFarClip = 2000.0;

constexpr int kTile = 16;

/// Grey level of a lit surface (or of the sky when there is no hit).
double ShadeHit(const Scene& scene, bool found, const SurfaceHit& hit, const Ray& ray, double pixel_angle) {
  if (!found) return 175.0 + 55.0 * std::clamp(ray.dir.z(), 0.0, 1.0);  // a featureless sky
  const double cos_view = std::max(0.2, std::abs(hit.normal.dot(ray.dir)));
  const double albedo = scene.Albedo(hit, hit.t * pixel_angle / cos_view);
  const double light = 0.55 + 0.45 * std::max(0.0, hit.normal.dot(kSun));
  return 250.0 * albedo * light;
}

/// Smooths a mono8 image by a Gaussian of sigma px (separable, edges clamped).
void GaussianBlur(int w, int h, double sigma, std::vector<uint8_t>* pixels) {
  const int r = static_cast<int>(std::ceil(3.0 * sigma));
  std::vector<double> k(2 * r + 1);
  double sum = 0.0;
  for (int i = -r; i <= r; ++i) sum += k[i + r] = std::exp(-0.5 * i * i / (sigma * sigma));
  for (double& v : k) v /= sum;
  std::vector<double> tmp(static_cast<size_t>(w) * h);
  const auto at = [&](int u, int v) { return static_cast<size_t>(v) * w + u; };
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      double acc = 0.0;
      for (int i = -r; i <= r; ++i) acc += k[i + r] * (*pixels)[at(std::clamp(u + i, 0, w - 1), v)];
      tmp[at(u, v)] = acc;
    }
  }
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      double acc = 0.0;
      for (int i = -r; i <= r; ++i) acc += k[i + r] * tmp[at(u, std::clamp(v + i, 0, h - 1))];
      (*pixels)[at(u, v)] = static_cast<uint8_t>(std::clamp(std::lround(acc), 0L, 255L));
    }
  }
}

}  // namespace

double CameraRenderer::ExposureGain(int64_t t_ns, uint64_t seed) const {
  if (spec_.exposure_swing <= 0.0) return 1.0;
  // Two slow swings (periods 3-8 s) with random phases: the auto-exposure following the scene.
  const uint32_t s = static_cast<uint32_t>(seed);
  const double p1 = 3.0 + 5.0 * Hash01(s, 1, 0), p2 = 3.0 + 5.0 * Hash01(s, 2, 0);
  const double f1 = 2.0 * M_PI * Hash01(s, 3, 0), f2 = 2.0 * M_PI * Hash01(s, 4, 0);
  const double t = NsToSec(t_ns);
  return 1.0 + spec_.exposure_swing * (0.6 * std::sin(2.0 * M_PI * t / p1 + f1) + 0.4 * std::sin(2.0 * M_PI * t / p2 + f2));
}

std::vector<CameraRenderer::Tile> CameraRenderer::MakeTiles(const visual::CameraModel& model,
                                                            const std::vector<Eigen::Vector3f>& bearing,
                                                            const std::vector<float>& pixel_angle) {
  std::vector<Tile> tiles;
  const int w = model.Width(), h = model.Height();
  for (int v0 = 0; v0 < h; v0 += kTile) {
    for (int u0 = 0; u0 < w; u0 += kTile) {
      Tile t{u0, v0, std::min(w, u0 + kTile), std::min(h, v0 + kTile), Eigen::Vector3d::Zero(), 1.0, 0.0};
      for (int v = t.v0; v < t.v1; ++v) {
        for (int u = t.u0; u < t.u1; ++u) {
          if (pixel_angle[static_cast<size_t>(v) * w + u] > 0.0f) t.axis += bearing[static_cast<size_t>(v) * w + u].cast<double>();
        }
      }
      if (t.axis.norm() < 1e-9) continue;  // fully masked
      t.axis.normalize();
      double half = 0.0;
      for (int v = t.v0; v < t.v1; ++v) {
        for (int u = t.u0; u < t.u1; ++u) {
          const size_t i = static_cast<size_t>(v) * w + u;
          if (pixel_angle[i] <= 0.0f) continue;
          half = std::max(half, std::acos(std::clamp(t.axis.dot(bearing[i].cast<double>()), -1.0, 1.0)));
        }
      }
      half = std::min(M_PI, half + 1e-3);
      t.cos_half = std::cos(half);
      t.sin_half = std::sin(half);
      tiles.push_back(t);
    }
  }
  return tiles;
}

std::unique_ptr<CameraRenderer> CameraRenderer::Create(const CameraSpec& spec, std::string* error) {
  auto r = std::unique_ptr<CameraRenderer>(new CameraRenderer());
  r->spec_ = spec;
  r->model_ = visual::MakeCameraModel(spec.params, error);
  if (!r->model_) return nullptr;
  const int w = r->model_->Width(), h = r->model_->Height();
  Eigen::Vector2d center(0.5 * w, 0.5 * h);
  r->model_->Project(Eigen::Vector3d::UnitZ(), &center);
  r->bearing_.resize(static_cast<size_t>(w) * h);
  r->pixel_angle_.assign(static_cast<size_t>(w) * h, 0.0f);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const Eigen::Vector2d uv(u, v);
      Eigen::Vector3d b, b_next;
      if (spec.mask_radius > 0.0 && (uv - center).norm() > spec.mask_radius) continue;
      if (!r->model_->Lift(uv, &b) || !r->model_->Lift(uv + Eigen::Vector2d(1.0, 0.0), &b_next)) continue;
      const size_t i = static_cast<size_t>(v) * w + u;
      r->bearing_[i] = b.cast<float>();
      r->pixel_angle_[i] = static_cast<float>(std::max(1e-6, std::acos(std::clamp(b.dot(b_next), -1.0, 1.0))));
    }
  }
  r->tiles_ = MakeTiles(*r->model_, r->bearing_, r->pixel_angle_);
  return r;
}

double CameraRenderer::Shade(const Scene& scene, const Ray& ray, double pixel_angle, double t_max, int* hint) {
  SurfaceHit hit;
  const bool found = scene.Intersect(ray, 1e-3, t_max, &hit, hint);
  return ShadeHit(scene, found, hit, ray, pixel_angle);
}

void CameraRenderer::RenderTile(const Scene& scene, const Tile& tile, const Eigen::Isometry3d& T_w_c, uint64_t seed,
                                bool noise, ImageFrame* frame) const {
  // Candidates: solids whose bounding sphere meets the tile's cone, nearest first.
  const Eigen::Vector3d o = T_w_c.translation();
  const Eigen::Vector3d axis = T_w_c.linear() * tile.axis;
  std::vector<std::pair<double, int>> cand;
  for (int i = 0; i < static_cast<int>(scene.NumPrimitives()); ++i) {
    const Eigen::Vector4d& s = scene.BoundingSphere(i);
    const Eigen::Vector3d c = s.head<3>() - o;
    const double d = c.norm(), r = s[3];
    if (d - r > kFarClip) continue;
    if (d > r) {
      // Inside the cone grown by the sphere's angular radius b: angle(c, axis) <= half + b.
      const double sin_b = r / d, cos_b = std::sqrt(1.0 - sin_b * sin_b);
      const double cos_limit = tile.cos_half * cos_b - tile.sin_half * sin_b;  // cos(half + b)
      const bool wide = tile.sin_half * cos_b + tile.cos_half * sin_b < 0.0;   // half + b > pi
      if (!wide && c.dot(axis) < cos_limit * d) continue;
    }
    cand.emplace_back(std::max(0.0, d - r), i);
  }
  std::sort(cand.begin(), cand.end());
  std::vector<int> ids(cand.size());
  std::vector<double> near(cand.size());
  for (size_t k = 0; k < cand.size(); ++k) {
    near[k] = cand[k].first;
    ids[k] = cand[k].second;
  }
  std::mt19937_64 rng(seed ^ (static_cast<uint64_t>(frame->index) * 0x9e3779b97f4a7c15ULL) ^
                      (static_cast<uint64_t>(tile.v0 * 4096 + tile.u0) * 0xbf58476d1ce4e5b9ULL));
  std::normal_distribution<double> gauss(0.0, spec_.noise_sigma);
  const int w = frame->width;
  Ray ray;
  ray.origin = o;
  ray.time = NsToSec(frame->t_ns);  // a global shutter
  SurfaceHit hit;
  for (int v = tile.v0; v < tile.v1; ++v) {
    for (int u = tile.u0; u < tile.u1; ++u) {
      const size_t i = static_cast<size_t>(v) * w + u;
      if (pixel_angle_[i] <= 0.0f) continue;  // outside the lens' image circle
      ray.dir = T_w_c.linear() * bearing_[i].cast<double>();
      const bool found = scene.IntersectCandidates(ray, 1e-3, kFarClip, ids, near, &hit);
      double g = ShadeHit(scene, found, hit, ray, pixel_angle_[i]);
      if (noise) g += gauss(rng);
      frame->pixels[i] = static_cast<uint8_t>(std::clamp(std::lround(g), 0L, 255L));
    }
  }
}

ImageFrame CameraRenderer::Render(const Scene& scene, const spline::CubicTrajectory& traj, int64_t index,
                                  int64_t t_ns, uint64_t seed, bool noise, int threads) const {
  const int w = model_->Width(), h = model_->Height();
  ImageFrame frame;
  frame.index = index;
  frame.t_ns = t_ns;
  frame.width = w;
  frame.height = h;
  frame.pixels.assign(static_cast<size_t>(w) * h, 0);
  const auto pose = traj.PoseAt(t_ns);
  CLIC_ASSERT(pose.has_value(), "image time outside the ground-truth trajectory");
  const Eigen::Isometry3d T_w_c = Eigen::Translation3d(pose->p_w_b) * pose->q_w_b * spec_.T_imu_cam;
  ParallelFor(static_cast<int>(tiles_.size()), threads,
              [&](int k) { RenderTile(scene, tiles_[k], T_w_c, seed, noise, &frame); });
  const double gain = ExposureGain(t_ns, seed);
  if (gain != 1.0) {
    for (uint8_t& p : frame.pixels) p = static_cast<uint8_t>(std::clamp(std::lround(gain * p), 0L, 255L));
  }
  const double sigma = spec_.blur_px * Hash01(static_cast<uint32_t>(seed), index, 5);
  if (sigma >= 0.3) GaussianBlur(w, h, sigma, &frame.pixels);
  return frame;
}

}  // namespace clic::sim
