#pragma once
/// The simulator: motion -> ground-truth spline of the IMU -> scene around the path -> IMU,
/// LiDAR, camera and prism measurements, handed to a sink in the order a recorder would see them.
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "clic/sim/layout.h"
#include "clic/sim/motion.h"

namespace clic::sim {

/// A sensor silent over [start_s, start_s + duration_s) of true time (from the sequence start).
struct Dropout {
  std::string sensor;  ///< "imu", "camera", "lidar" (all), "lidar0", "lidar1"
  double start_s = 0.0;
  double duration_s = 0.0;
};

/// Opt-in departures from ideal sensors (all 0: ideal), drawn from the seed; each documented in
/// docs/simulator.md. RealisticImperfections() is a dataset-like mix.
struct Imperfections {
  double lidar_range_noise_per_m = 0.0;  ///< the range noise grows by this per m of range (m/m)
  double lidar_beam_range_error = 0.0;   ///< each laser's ranges off by N(0, this) m
  double lidar_mixed_pixels = 0.0;       ///< probability of a mixed return at a depth edge (> 0.3 m)
  /// IMU vibration (m/s^2 RMS on the accelerometer; the gyro 0.02 rad/s per m/s^2), six tones per
  /// axis in the platform's band: a drone's motors 100-250 Hz, otherwise 20-80 Hz.
  double imu_vibration = 0.0;
  double imu_scale_error = 0.0;   ///< each axis' scale factor off by N(0, this) (gyro and accelerometer)
  double imu_misalignment = 0.0;  ///< each pair of axes misaligned by N(0, this) rad
  /// A slow bias drift: the accelerometer's by N(0, this) m/s^2 per axis, the gyro's by N(0, this
  /// / 20) rad/s, approached with a 120 s time constant.
  double imu_bias_drift = 0.0;
  double camera_exposure = 0.0;  ///< the gain swings by up to +-this over 3-8 s
  double camera_blur_px = 0.0;   ///< each frame blurred by a Gaussian of up to this sigma (px)
  /// Uneven ground: a smooth heightfield within +-this (m), waves 8-40 m long; vehicles follow it
  /// (height and tilt), walkers its height. Scenes with a ground only.
  double terrain_amplitude = 0.0;
  /// Vegetation: tree crowns (and hedges along the campus route) are volumes of leaves, this many
  /// per metre of ray on average (0: solid crowns, no hedges).
  double vegetation_density = 0.0;
  /// Moving objects, seen by each ray at its own time: cars 4 m beside the route at 3-8 m/s, and
  /// pedestrians 2-4 m beside it at 1-1.6 m/s, each going back and forth.
  double cars = 0.0;
  double people = 0.0;
};

/// The mix --imperfections realistic turns on: ranges noisier far away (2 cm + 1 mm/m), beams 1 cm
/// and 0.05 degrees off, mixed returns at half the depth edges, vibration (a drone's motors 1 m/s^2,
/// a vehicle's or a walker's 0.5 m/s^2), 0.2 % scale and 1 mrad misalignment errors, a bias drift
/// of 0.02 m/s^2, exposure swinging +-25 %, blur up to 1 px; crowns and hedges of 2 leaves per m;
/// where the scene has them, uneven ground of +-0.15 m (campus, open field, streets), 4 cars
/// (campus, streets, tunnel, highway) and 6 pedestrians (hall, campus, corridor, streets, open field).
Imperfections RealisticImperfections(ScenePreset scene);

struct SimulatorOptions {
  std::string layout = "viral";
  ScenePreset scene = ScenePreset::kHall;
  MotionOptions motion;
  uint32_t seed = 1;
  /// LiDARs to simulate: -1 all of the layout's, otherwise the first n.
  int num_lidars = -1;
  bool camera = true;
  /// Off: exact IMU (no noise, zero bias), exact ranges, noiseless images.
  bool noise = true;
  /// Scale of the random initial biases (gyro ~3e-3 rad/s, accel ~5e-2 m/s^2 per axis at 1).
  double bias_scale = 1.0;
  /// The initial accelerometer bias (m/s^2, IMU frame) instead of a random one (with noise on).
  std::optional<Eigen::Vector3d> accel_bias;
  /// The initial gyro bias (rad/s, IMU frame) likewise.
  std::optional<Eigen::Vector3d> gyro_bias;
  /// Clock offsets (s): a sensor's header stamps are true time + offset.
  double imu_time_offset = 0.0;
  double camera_time_offset = 0.0;
  double lidar_time_offset = 0.0;
  std::vector<Dropout> dropouts;
  /// open_field: nothing but the ground within this distance of the path (m); <= 0: the LiDARs'
  /// maximum range + 10 m, so that they see the ground only.
  double open_field_clearance = 0.0;
  /// LiDAR intrinsic miscalibration: each laser's elevation is off by N(0, this) degrees (drawn
  /// once per laser from the seed), its points reported along the nominal one -- the kind of
  /// systematic error that makes real LiDAR odometry drift. 0: exact beams.
  double lidar_beam_error_deg = 0.0;
  Imperfections imperfections;
  /// The translation of every LiDAR's extrinsic T_imu_lidar (m, IMU frame) instead of the
  /// layout's: a lever arm between the IMU and the LiDAR (the rotation stays the layout's).
  std::optional<Eigen::Vector3d> lidar_lever_arm;
  /// Header stamp of true time 0 (ns); Unix-like by default.
  int64_t start_stamp_ns = 1600000000LL * 1000000000LL;
  /// Knot spacing of the ground-truth spline (s) and rate of ground_truth.tum (Hz).
  double truth_knot_dt = 0.01;
  double truth_rate_hz = 200.0;
  int threads = 2;
};

/// What the simulator emits. `record_ns` is the bag (receive) time; header stamps are in the
/// structs' `stamp_ns`.
class SimSink {
 public:
  virtual ~SimSink() = default;
  virtual void Imu(const ImuSample& s, int64_t stamp_ns, int64_t record_ns) = 0;
  virtual void Lidar(const LidarScan& scan, int64_t stamp_ns, int64_t record_ns) = 0;
  virtual void Image(const ImageFrame& frame, int64_t stamp_ns, int64_t record_ns) = 0;
  virtual void Prism(const Eigen::Vector3d& p_w, int64_t stamp_ns, int64_t record_ns) = 0;
};

class Simulator {
 public:
  /// Builds the motion, the ground truth and the scene; false with *error on bad options.
  bool Init(const SimulatorOptions& options, std::string* error);
  /// Generates every measurement in 0.5 s chunks; progress(fraction) after each chunk.
  void Run(SimSink* sink, const std::function<void(double)>& progress = nullptr);

  const SimulatorOptions& Options() const { return o_; }
  const DatasetLayout& Layout() const { return layout_; }
  const Scene& GetScene() const { return scene_; }
  /// T_w_imu(t), t in true time from 0 (ns).
  const spline::CubicTrajectory& GroundTruth() const { return *truth_; }
  const Eigen::Vector3d& InitialGyroBias() const { return gyro_bias_; }
  const Eigen::Vector3d& InitialAccelBias() const { return accel_bias_; }
  /// The IMU's drawn scale, misalignment, vibration and drift (Imperfections).
  const ImuErrors& DrawnImuErrors() const { return imu_errors_; }
  /// Duration with complete data (s): the ground-truth range.
  double DurationS() const;

 private:
  bool Silent(const std::string& sensor, int64_t t_ns) const;
  /// Draws and sets the sensors' imperfections (o_.imperfections, o_.lidar_beam_error_deg).
  void ApplyImperfections();
  /// The cars and pedestrians of o_.imperfections beside the route (points 1 m apart, directions).
  void AddMovers(const std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>>& route);
  void Chunk(int64_t begin_ns, int64_t end_ns, SimSink* sink);

  SimulatorOptions o_;
  DatasetLayout layout_;
  Scene scene_;
  std::optional<spline::CubicTrajectory> truth_;
  std::unique_ptr<ImuSimulator> imu_;
  ImuErrors imu_errors_;
  std::unique_ptr<CameraRenderer> camera_;
  Eigen::Vector3d gyro_bias_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_bias_ = Eigen::Vector3d::Zero();
  int64_t next_imu_ = 0;
};

}  // namespace clic::sim
