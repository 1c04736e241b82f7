#include "clic/sim/texture.h"

#include <algorithm>
#include <cmath>

namespace clic::sim {
namespace {

/// Weights of the (at most two) unit cells that a window [x - w/2, x + w/2] overlaps, w <= 1:
/// returns the index of the first cell and the weight of the second.
void BoxFilter1d(double x, double w, int64_t* first, double* second_weight) {
  const double lo = x - 0.5 * w;
  const double cell = std::floor(lo);
  *first = static_cast<int64_t>(cell);
  const double boundary = cell + 1.0;
  const double hi = x + 0.5 * w;
  *second_weight = hi > boundary ? (hi - boundary) / w : 0.0;
}

/// Cell pattern in [-0.5, 0.5], box-filtered over the footprint (both in cell units).
double Cells(uint32_t seed, const Eigen::Vector2d& p, double footprint) {
  const double w = std::clamp(footprint, 1e-6, 1.0);
  int64_t ix, iy;
  double wx, wy;
  BoxFilter1d(p.x(), w, &ix, &wx);
  BoxFilter1d(p.y(), w, &iy, &wy);
  const double v00 = Hash01(seed, ix, iy), v10 = Hash01(seed, ix + 1, iy);
  const double v01 = Hash01(seed, ix, iy + 1), v11 = Hash01(seed, ix + 1, iy + 1);
  const double v = (1 - wx) * (1 - wy) * v00 + wx * (1 - wy) * v10 + (1 - wx) * wy * v01 + wx * wy * v11;
  // Beyond one cell per footprint the pattern averages out: fade its contrast.
  const double fade = footprint > 1.0 ? 1.0 / footprint : 1.0;
  return fade * (v - 0.5);
}

/// Smooth (quintic-interpolated) lattice value noise in [-0.5, 0.5].
double ValueNoise(uint32_t seed, const Eigen::Vector2d& p) {
  const double fx = std::floor(p.x()), fy = std::floor(p.y());
  const int64_t ix = static_cast<int64_t>(fx), iy = static_cast<int64_t>(fy);
  auto fade = [](double t) { return t * t * t * (t * (t * 6.0 - 15.0) + 10.0); };
  const double sx = fade(p.x() - fx), sy = fade(p.y() - fy);
  const double a = Hash01(seed, ix, iy), b = Hash01(seed, ix + 1, iy);
  const double c = Hash01(seed, ix, iy + 1), d = Hash01(seed, ix + 1, iy + 1);
  return (a + sx * (b - a)) + sy * ((c + sx * (d - c)) - (a + sx * (b - a))) - 0.5;
}

}  // namespace

double Hash01(uint32_t seed, int64_t x, int64_t y) {
  // splitmix64 finalizer of the combined key.
  uint64_t h = (static_cast<uint64_t>(seed) << 32) ^ (static_cast<uint64_t>(x) * 0x9E3779B97F4A7C15ULL) ^
               (static_cast<uint64_t>(y) * 0xC2B2AE3D27D4EB4FULL);
  h ^= h >> 30;
  h *= 0xBF58476D1CE4E5B9ULL;
  h ^= h >> 27;
  h *= 0x94D049BB133111EBULL;
  h ^= h >> 31;
  return static_cast<double>(h >> 11) * (1.0 / 9007199254740992.0);
}

double Albedo(const Material& m, const Eigen::Vector2d& uv, int face, double footprint) {
  const uint32_t seed = m.seed * 31U + static_cast<uint32_t>(face) * 7919U;
  double a = m.base;
  // Cells, offset per face so adjacent faces differ.
  a += 2.0 * m.cell_contrast * Cells(seed, uv / m.cell_size, footprint / m.cell_size);
  // Two octaves of value noise, wavelengths noise_scale * {2, 1}, faded below the footprint.
  double amplitude = m.noise_contrast;
  double wavelength = 2.0 * m.noise_scale;
  for (int octave = 0; octave < 2; ++octave) {
    const double ratio = footprint / wavelength;  // > 0.5: the octave aliases
    const double weight = std::clamp(2.0 - 4.0 * ratio, 0.0, 1.0);
    if (weight > 0.0) {
      a += 2.0 * amplitude * weight * ValueNoise(seed + 101U * (octave + 1), uv / wavelength);
    }
    amplitude *= 0.6;
    wavelength *= 0.5;
  }
  return std::clamp(a, 0.02, 0.98);
}

}  // namespace clic::sim
