#pragma once
/// Procedural surface textures for the simulated camera and LiDAR intensity.
///
/// A texture is a function of the surface coordinates (metres) and of the footprint (the size of
/// the surface patch one pixel or beam covers). It combines
///   - cells: a grid of patches of random grey levels (sharp edges and corners for the corner
///     detector), box-filtered exactly over the footprint so distant surfaces do not alias;
///   - value noise: two octaves of smooth lattice noise, each faded out once its wavelength
///     falls below the footprint (a procedural mip-map).
/// Everything is a pure function of the material seed, so frames are repeatable.
#include <Eigen/Core>
#include <cstdint>

namespace clic::sim {

struct Material {
  uint32_t seed = 1;          ///< texture seed
  double base = 0.5;          ///< mean albedo in (0, 1)
  double cell_contrast = 0.4; ///< amplitude of the cell pattern
  double cell_size = 0.5;     ///< cell edge length (m)
  double noise_contrast = 0.15;  ///< amplitude of the value noise
  double noise_scale = 0.25;  ///< wavelength of the finest noise octave (m)
  double lidar_reflectivity = 1.0;  ///< multiplies the albedo for LiDAR reflectivity
};

/// Albedo in [0.02, 0.98] at surface coordinates uv (face index varies the pattern per face).
double Albedo(const Material& m, const Eigen::Vector2d& uv, int face, double footprint);

/// Deterministic hash of integers to [0, 1).
double Hash01(uint32_t seed, int64_t x, int64_t y);

}  // namespace clic::sim
