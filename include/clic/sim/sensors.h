#pragma once
/// Simulated sensors: spinning LiDARs (Velodyne VLP-16, Ouster OS1-16/64) with true motion
/// distortion, an IMU with white noise and bias random walk, and a ray-cast camera.
#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "clic/sim/scene.h"
#include "clic/spline/trajectory.h"
#include "clic/visual/camera_model.h"

namespace clic::sim {

/// Gravity in the world frame (z up): specific force f = R^T (a - g).
inline Eigen::Vector3d Gravity() { return Eigen::Vector3d(0.0, 0.0, -9.81); }

// ------------------------------------------------------------------------------------- LiDAR
enum class LidarModel { kVlp16, kOs1_16, kOs1_64 };

struct LidarSpec {
  LidarModel model = LidarModel::kVlp16;
  std::string topic;
  std::string frame_id;
  Eigen::Isometry3d T_imu_lidar = Eigen::Isometry3d::Identity();
  bool stamp_at_end = false;  ///< header stamp = scan end (NTU VIRAL) instead of scan start
  double rate_hz = 10.0;
  double phase_s = 0.0;       ///< scans start at phase_s + k / rate_hz (true time)
  double range_noise = 0.02;  ///< m, 1 sigma along the beam
  double min_range = 0.5;
  double max_range = 100.0;
  double dropout = 0.005;     ///< probability that a return is lost
  /// Intrinsic miscalibration (rad, per laser): each laser fires this far off its nominal
  /// elevation while its points are reported along the nominal one (empty: none).
  std::vector<double> elevation_error;
  /// Per-laser range offset (m, added to every range of that laser; empty: none).
  std::vector<double> range_error;
  /// The range noise grows with the range: 1 sigma = range_noise + this * range (m per m).
  double range_noise_per_m = 0.0;
  /// Mixed pixels: a return whose beam (3 mrad) straddles a depth edge of more than 0.3 m lies,
  /// with this probability, between the two surfaces (uniformly).
  double mixed_pixels = 0.0;
};

/// Beam layout of a model. Lasers are listed in firing order within a column.
struct LidarGeometry {
  int lasers = 16;
  int columns = 1800;
  std::vector<double> elevation;       ///< rad, per laser
  std::vector<double> azimuth_offset;  ///< rad, per laser (Ouster's beam azimuth angles)
  std::vector<int> ring;               ///< ring index reported for each laser
  double firing_interval_s = 0.0;      ///< time between lasers within a column (Velodyne)
  bool organized = false;              ///< Ouster: organized cloud with zeros for no-returns
  bool clockwise = true;
};
LidarGeometry GeometryOf(LidarModel model);
const char* LidarModelName(LidarModel model);

struct LidarPoint {
  Eigen::Vector3f p = Eigen::Vector3f::Zero();  ///< sensor frame at the point's own time
  float intensity = 0.0f;
  uint16_t reflectivity = 0;
  uint16_t ambient = 0;
  uint32_t range_mm = 0;
  uint16_t ring = 0;
  int64_t t_ns = 0;  ///< true time of the return
  bool valid = false;
  HitLabel label = HitLabel::kStatic;  ///< what the return came from
};

/// One revolution. Organized scans hold height x width points, row = ring, no-returns zeroed;
/// unorganized scans hold the valid points in firing order.
struct LidarScan {
  int lidar = 0;
  int64_t index = 0;
  int64_t start_ns = 0;  ///< true time of the first column
  int64_t end_ns = 0;    ///< start + 1 / rate
  int width = 0;
  int height = 1;
  std::vector<LidarPoint> points;
  bool labelled = false;  ///< the scene has returns other than static (vegetation, movers)
};

/// Casts one scan: every point from the sensor pose T_w_imu(t) T_imu_lidar at its own time t.
/// `noise` off gives exact ranges and no dropouts. `threads` > 1 splits the columns.
LidarScan CastLidarScan(const Scene& scene, const spline::CubicTrajectory& T_w_imu, const LidarSpec& spec,
                        int lidar_index, int64_t scan_index, int64_t start_ns, uint64_t seed, bool noise,
                        int threads);

// --------------------------------------------------------------------------------------- IMU
struct ImuSpec {
  std::string topic;
  std::string frame_id;
  double rate_hz = 200.0;
  double gyro_noise = 1e-3;   ///< rad/s/sqrt(Hz)
  double gyro_walk = 1e-5;    ///< rad/s^2/sqrt(Hz)
  double accel_noise = 1e-2;  ///< m/s^2/sqrt(Hz)
  double accel_walk = 1e-4;   ///< m/s^3/sqrt(Hz)
  /// 9-axis IMU with an orientation field (LVI-SAM's Microstrain): orientation = R_w_lidar * this.
  bool with_orientation = false;
  Eigen::Matrix3d orientation_extrinsic = Eigen::Matrix3d::Identity();
};

struct ImuSample {
  int64_t t_ns = 0;  ///< true time
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();   ///< truth at this sample
  Eigen::Vector3d accel_bias = Eigen::Vector3d::Zero();  ///< truth at this sample
};

/// Departures of a real IMU from the white-noise model (all off by default).
struct ImuErrors {
  /// Scale-factor and misalignment: the measured rate is gyro_matrix * the true one (likewise
  /// the specific force).
  Eigen::Matrix3d gyro_matrix = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d accel_matrix = Eigen::Matrix3d::Identity();
  /// Vibration: sinusoids added to the samples (a frame's or a motor's; the displacement, below
  /// a micrometre, is not in the motion). Sampled as they are, so above half the rate they alias.
  struct Tone {
    int axis = 0;
    bool gyro = false;  ///< on the gyro (rad/s), else on the accelerometer (m/s^2)
    double freq_hz = 0.0, amplitude = 0.0, phase = 0.0;
  };
  std::vector<Tone> vibration;
  /// A slow drift of the biases (warming up): drift * (1 - exp(-t / drift_tau_s)) on top of the
  /// random walk.
  Eigen::Vector3d gyro_drift = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_drift = Eigen::Vector3d::Zero();
  double drift_tau_s = 120.0;
};

/// Generates samples in time order: w_m = M_g w + b_g + n_g, f_m = M_a R^T (a - g) + b_a + n_a
/// (+ vibration), biases random-walking between samples (+ drift). Discrete sigmas: noise *
/// sqrt(rate), walk * sqrt(1 / rate).
class ImuSimulator {
 public:
  ImuSimulator(const ImuSpec& spec, const Eigen::Vector3d& gyro_bias, const Eigen::Vector3d& accel_bias,
               uint64_t seed, bool noise, ImuErrors errors = {});
  /// The sample at true time t_ns (must not decrease between calls); nullopt outside the spline.
  std::optional<ImuSample> Sample(const spline::CubicTrajectory& T_w_imu, const Eigen::Matrix3d& R_imu_lidar,
                                  int64_t t_ns);

 private:
  ImuSpec spec_;
  ImuErrors errors_;
  Eigen::Vector3d bg_, ba_;
  std::mt19937_64 rng_;
  bool noise_;
  int64_t last_ns_ = std::numeric_limits<int64_t>::min();
};

// ------------------------------------------------------------------------------------ Camera
struct CameraSpec {
  std::string topic;
  std::string frame_id;
  visual::CameraParams params;
  double rate_hz = 20.0;
  double phase_s = 0.0;
  bool compressed = false;   ///< sensor_msgs/CompressedImage (JPEG) instead of Image
  int jpeg_quality = 90;
  Eigen::Isometry3d T_imu_cam = Eigen::Isometry3d::Identity();
  double mask_radius = 0.0;  ///< > 0: pixels farther from the principal point are black (fisheye)
  double noise_sigma = 1.5;  ///< grey levels
  /// Auto-exposure: the image's gain swings by up to +-this (relative) over 3-8 s.
  double exposure_swing = 0.0;
  /// Blur: each frame is smoothed by a Gaussian of up to this sigma (px; drawn per frame).
  double blur_px = 0.0;
};

struct ImageFrame {
  int64_t index = 0;
  int64_t t_ns = 0;  ///< true exposure time
  int width = 0;
  int height = 0;
  std::vector<uint8_t> pixels;  ///< mono8, row-major
};

/// Precomputed pixel rays of a camera; renders frames by ray casting the textured scene. Pixels are
/// cast in 16 x 16 tiles: the solids whose bounding spheres meet a tile's cone are the only
/// candidates of its rays, tested nearest first.
class CameraRenderer {
 public:
  /// Fails (returns nullptr, sets *error) on a bad camera model.
  static std::unique_ptr<CameraRenderer> Create(const CameraSpec& spec, std::string* error);
  ImageFrame Render(const Scene& scene, const spline::CubicTrajectory& T_w_imu, int64_t index, int64_t t_ns,
                    uint64_t seed, bool noise, int threads) const;
  const visual::CameraModel& Model() const { return *model_; }
  /// Angle subtended by pixel (u, v) (rad); 0 if the pixel is masked out.
  double PixelAngle(int u, int v) const { return pixel_angle_[static_cast<size_t>(v) * model_->Width() + u]; }
  /// The auto-exposure's gain at t (1 without camera exposure swings); seed as given to Render.
  double ExposureGain(int64_t t_ns, uint64_t seed) const;
  /// Grey level of a lit surface point seen along a ray (no noise): used by Render and the tests.
  static double Shade(const Scene& scene, const Ray& ray, double pixel_angle, double t_max, int* hint = nullptr);

 private:
  /// A block of pixels and the cone (camera frame) that holds all their rays.
  struct Tile {
    int u0, v0, u1, v1;
    Eigen::Vector3d axis;
    double cos_half, sin_half;
  };
  static std::vector<Tile> MakeTiles(const visual::CameraModel& model, const std::vector<Eigen::Vector3f>& bearing,
                                     const std::vector<float>& pixel_angle);
  void RenderTile(const Scene& scene, const Tile& tile, const Eigen::Isometry3d& T_w_c, uint64_t seed, bool noise,
                  ImageFrame* frame) const;

  CameraSpec spec_;
  std::unique_ptr<visual::CameraModel> model_;
  std::vector<Eigen::Vector3f> bearing_;  ///< per pixel, camera frame
  std::vector<float> pixel_angle_;        ///< per pixel (rad); 0 = masked out
  std::vector<Tile> tiles_;
};

/// Runs fn(i) for i in [0, n) on `threads` threads (contiguous blocks).
void ParallelFor(int n, int threads, const std::function<void(int)>& fn);

}  // namespace clic::sim
