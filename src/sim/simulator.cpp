#include "clic/sim/simulator.h"

#include <algorithm>
#include <cmath>
#include <variant>

namespace clic::sim {
namespace {

constexpr double kPlatformRateHz = 400.0;
constexpr int64_t kChunkNs = 500000000;

struct Event {
  int64_t record_ns;
  int64_t stamp_ns;
  std::variant<ImuSample, LidarScan, ImageFrame, Eigen::Vector3d> data;
};

/// k-th tick of a clock at rate_hz with a phase, in ns.
int64_t Tick(int64_t k, double rate_hz, double phase_s) {
  return std::llround((phase_s + static_cast<double>(k) / rate_hz) * 1e9);
}

/// First k with Tick(k) >= t_ns.
int64_t FirstTick(int64_t t_ns, double rate_hz, double phase_s) {
  int64_t k = static_cast<int64_t>(std::floor((NsToSec(t_ns) - phase_s) * rate_hz)) - 1;
  while (Tick(k, rate_hz, phase_s) < t_ns) ++k;
  return k;
}

/// Ground motions on uneven ground: every pose is lifted by the ground's height; a vehicle's is
/// also tilted with the ground's normal (a walker stays upright).
void FollowTerrain(const Terrain& terrain, MotionKind kind, std::vector<spline::TimedPose>* poses) {
  if (terrain.Flat() || kind == MotionKind::kDrone || kind == MotionKind::kDroneStraight) return;
  const bool vehicle = kind == MotionKind::kVehicle || kind == MotionKind::kHairpin || kind == MotionKind::kStraight;
  for (spline::TimedPose& p : *poses) {
    const Eigen::Vector2d xy = p.p_w_b.head<2>();
    p.p_w_b.z() += terrain.Height(xy);
    if (vehicle) p.q_w_b = (Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), terrain.Normal(xy)) * p.q_w_b).normalized();
  }
}

/// The route's points at least 1 m apart, each with its unit direction (for placing movers).
std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> Route(const std::vector<spline::TimedPose>& platform) {
  std::vector<Eigen::Vector2d> pts;
  for (const spline::TimedPose& p : platform) {
    if (pts.empty() || (p.p_w_b.head<2>() - pts.back()).norm() >= 1.0) pts.push_back(p.p_w_b.head<2>());
  }
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> route;
  for (size_t i = 0; i + 1 < pts.size(); ++i) route.emplace_back(pts[i], (pts[i + 1] - pts[i]).normalized());
  return route;
}

std::vector<spline::TimedPose> ImuPoses(const std::vector<spline::TimedPose>& platform, const Eigen::Isometry3d& T_p_i) {
  std::vector<spline::TimedPose> out = platform;
  const Eigen::Quaterniond q_p_i(T_p_i.linear());
  for (spline::TimedPose& p : out) {
    p.p_w_b = p.p_w_b + p.q_w_b * T_p_i.translation();
    p.q_w_b = (p.q_w_b * q_p_i).normalized();
  }
  return out;
}

}  // namespace

bool Simulator::Init(const SimulatorOptions& options, std::string* error) {
  o_ = options;
  if (!MakeLayout(o_.layout, &layout_)) {
    *error = "unknown layout '" + o_.layout + "' (expected lvi, viral or ncd)";
    return false;
  }
  const int available = static_cast<int>(layout_.lidars.size());
  if (o_.num_lidars == 0 || o_.num_lidars > available) {
    *error = "layout " + o_.layout + " has " + std::to_string(available) + " LiDAR(s); --lidars " +
             std::to_string(o_.num_lidars) + " is not possible";
    return false;
  }
  if (o_.num_lidars > 0) layout_.lidars.resize(o_.num_lidars);
  if (o_.lidar_lever_arm) {
    for (LidarSpec& l : layout_.lidars) l.T_imu_lidar.translation() = *o_.lidar_lever_arm;
  }
  MotionOptions motion = o_.motion;
  motion.seed = o_.seed;
  auto platform = GeneratePlatformMotion(motion, kPlatformRateHz, error);
  if (platform.empty()) return false;
  const Terrain terrain = Terrain::Random(o_.imperfections.terrain_amplitude, 8.0, 40.0, o_.seed * 0x94D049BB133111EBULL + 3);
  FollowTerrain(terrain, o_.motion.kind, &platform);
  spline::FitOptions fit;
  fit.dt_ns = SecToNs(o_.truth_knot_dt);
  truth_ = spline::FitTrajectory(ImuPoses(platform, layout_.T_platform_imu), fit);
  if (!truth_) {
    *error = "could not fit the ground-truth spline";
    return false;
  }
  SceneOptions scene;
  scene.preset = o_.scene;
  scene.seed = o_.seed;
  double max_range = 0.0;
  for (const LidarSpec& l : layout_.lidars) max_range = std::max(max_range, l.max_range);
  scene.open_field_min_distance = o_.open_field_clearance > 0.0 ? o_.open_field_clearance : max_range + 10.0;
  scene.clearance = o_.scene == ScenePreset::kHall ? 1.2 : 2.5;
  for (size_t k = 0; k < platform.size(); k += 40) scene.path.push_back(platform[k].p_w_b);
  scene.vegetation_density = o_.imperfections.vegetation_density;
  scene_ = BuildScene(scene, error);
  if (scene_.NumPrimitives() == 0 && !scene_.HasGround()) return false;
  if (!terrain.Flat() && scene_.HasGround()) scene_.SetTerrain(terrain);
  AddMovers(Route(platform));
  ApplyImperfections();
  std::mt19937_64 rng(o_.seed * 0x2545F4914F6CDD1DULL + 7);
  std::normal_distribution<double> n(0.0, 1.0);
  if (o_.noise) {
    gyro_bias_ = o_.bias_scale * 3e-3 * Eigen::Vector3d(n(rng), n(rng), n(rng));
    accel_bias_ = o_.bias_scale * 5e-2 * Eigen::Vector3d(n(rng), n(rng), n(rng));
    if (o_.accel_bias) accel_bias_ = *o_.accel_bias;
    if (o_.gyro_bias) gyro_bias_ = *o_.gyro_bias;
  }
  imu_ = std::make_unique<ImuSimulator>(layout_.imu, gyro_bias_, accel_bias_, rng(), o_.noise, imu_errors_);
  if (o_.camera) {
    camera_ = CameraRenderer::Create(layout_.camera, error);
    if (!camera_) return false;
  }
  next_imu_ = 0;
  return true;
}

Imperfections RealisticImperfections(ScenePreset scene) {
  using S = ScenePreset;
  Imperfections i;
  i.terrain_amplitude = scene == S::kCampus || scene == S::kOpenField || scene == S::kStreets ? 0.15 : 0.0;
  i.vegetation_density = 2.0;
  i.cars = scene == S::kCampus || scene == S::kStreets || scene == S::kTunnel || scene == S::kHighway ? 4 : 0;
  i.people = scene == S::kHall || scene == S::kCampus || scene == S::kCorridor || scene == S::kStreets ||
                     scene == S::kOpenField ? 6 : 0;
  i.lidar_range_noise_per_m = 0.001;
  i.lidar_beam_range_error = 0.01;
  i.lidar_mixed_pixels = 0.5;
  i.imu_vibration = 1.0;  // the drone's; ApplyImperfections halves it for the other platforms
  i.imu_scale_error = 0.002;
  i.imu_misalignment = 0.001;
  i.imu_bias_drift = 0.02;
  i.camera_exposure = 0.25;
  i.camera_blur_px = 1.0;
  return i;
}

void Simulator::ApplyImperfections() {
  const Imperfections& im = o_.imperfections;
  if (o_.lidar_beam_error_deg > 0.0) {
    std::mt19937_64 beams(o_.seed * 0x9E3779B97F4A7C15ULL + 11);  // its own draws: the others stay as they were
    std::normal_distribution<double> e(0.0, o_.lidar_beam_error_deg * M_PI / 180.0);
    for (LidarSpec& l : layout_.lidars) {
      l.elevation_error.clear();
      for (int k = 0; k < GeometryOf(l.model).lasers; ++k) l.elevation_error.push_back(e(beams));
    }
  }
  // Their own draws: a sequence without imperfections stays as it was.
  std::mt19937_64 rng(o_.seed * 0xD1B54A32D192ED03ULL + 23);
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (LidarSpec& l : layout_.lidars) {
    l.range_noise_per_m = im.lidar_range_noise_per_m;
    l.mixed_pixels = im.lidar_mixed_pixels;
    l.range_error.clear();
    if (im.lidar_beam_range_error > 0.0) {
      for (int k = 0; k < GeometryOf(l.model).lasers; ++k) l.range_error.push_back(im.lidar_beam_range_error * n(rng));
    }
  }
  const auto matrix = [&] {
    Eigen::Matrix3d m = Eigen::Matrix3d::Identity();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) m(r, c) += (r == c ? im.imu_scale_error : im.imu_misalignment) * n(rng);
    }
    return m;
  };
  imu_errors_ = ImuErrors();
  imu_errors_.gyro_matrix = matrix();
  imu_errors_.accel_matrix = matrix();
  if (im.imu_vibration > 0.0) {
    const bool drone = o_.motion.kind == MotionKind::kDrone || o_.motion.kind == MotionKind::kDroneStraight;
    const double lo = drone ? 100.0 : 20.0, hi = drone ? 250.0 : 80.0;
    const double rms = drone ? im.imu_vibration : 0.5 * im.imu_vibration;
    constexpr int kTones = 6;  // per axis: six sinusoids of amplitude a have an RMS of a sqrt(3)
    for (int axis = 0; axis < 3; ++axis) {
      for (int k = 0; k < kTones; ++k) {
        const double f = lo + (hi - lo) * u(rng), phase = 2.0 * M_PI * u(rng);
        imu_errors_.vibration.push_back({axis, false, f, rms / std::sqrt(0.5 * kTones), phase});
        imu_errors_.vibration.push_back({axis, true, f, 0.02 * rms / std::sqrt(0.5 * kTones), phase + 1.0});
      }
    }
  }
  imu_errors_.accel_drift = im.imu_bias_drift * Eigen::Vector3d(n(rng), n(rng), n(rng));
  imu_errors_.gyro_drift = im.imu_bias_drift / 20.0 * Eigen::Vector3d(n(rng), n(rng), n(rng));
  layout_.camera.exposure_swing = im.camera_exposure;
  layout_.camera.blur_px = im.camera_blur_px;
}

void Simulator::AddMovers(const std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>>& route) {
  const int cars = static_cast<int>(std::lround(o_.imperfections.cars));
  const int people = static_cast<int>(std::lround(o_.imperfections.people));
  if (route.size() < 2 || cars + people == 0) return;
  std::mt19937_64 rng(o_.seed * 0xBF58476D1CE4E5B9ULL + 29);  // its own draws
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const auto material = [&](double base) {
    Material m;
    m.seed = static_cast<uint32_t>(rng());
    m.base = base;
    m.cell_size = 0.3;
    return scene_.AddMaterial(m);
  };
  for (int i = 0; i < cars; ++i) {
    Mover car;
    car.body.shape = Shape::kBox;
    car.body.half = Eigen::Vector3d(2.2, 0.9, 0.7);
    car.body.center = Eigen::Vector3d(0.0, 0.0, 0.85);
    car.body.material = material(0.2 + 0.6 * u(rng));
    const double side = i % 2 == 0 ? 4.0 : -4.0;
    for (const auto& [p, dir] : route) car.path.push_back(p + side * Eigen::Vector2d(-dir.y(), dir.x()));
    car.speed = 3.0 + 5.0 * u(rng);
    car.start = 2.0 * u(rng) * static_cast<double>(route.size());  // about the route's length in m, twice
    scene_.AddMover(std::move(car));
  }
  for (int i = 0; i < people; ++i) {
    const auto& [p, dir] = route[std::min(route.size() - 1, static_cast<size_t>(u(rng) * route.size()))];
    const Eigen::Vector2d side(-dir.y(), dir.x());
    const Eigen::Vector2d c = p + (2.0 + 2.0 * u(rng)) * (u(rng) < 0.5 ? -1.0 : 1.0) * side;
    const double half_length = 4.0 + 4.0 * u(rng);
    Mover person;
    person.body.shape = Shape::kCylinder;
    person.body.radius = 0.25;
    person.body.half_height = 0.87;
    person.body.center = Eigen::Vector3d(0.0, 0.0, 0.87);
    person.body.material = material(0.2 + 0.5 * u(rng));
    person.path = {c - half_length * dir, c + half_length * dir};
    person.speed = 1.0 + 0.6 * u(rng);
    person.start = 4.0 * half_length * u(rng);
    scene_.AddMover(std::move(person));
  }
}

double Simulator::DurationS() const { return NsToSec(truth_->MaxTimeNs()); }

bool Simulator::Silent(const std::string& sensor, int64_t t_ns) const {
  const double t = NsToSec(t_ns);
  for (const Dropout& d : o_.dropouts) {
    const bool match = d.sensor == sensor || (d.sensor == "lidar" && sensor.rfind("lidar", 0) == 0);
    if (match && t >= d.start_s && t < d.start_s + d.duration_s) return true;
  }
  return false;
}

void Simulator::Run(SimSink* sink, const std::function<void(double)>& progress) {
  const int64_t end_ns = truth_->MaxTimeNs();
  for (int64_t b = 0; b < end_ns; b += kChunkNs) {
    Chunk(b, std::min(end_ns, b + kChunkNs), sink);
    if (progress) progress(std::min(1.0, static_cast<double>(b + kChunkNs) / static_cast<double>(end_ns)));
  }
}

void Simulator::Chunk(int64_t begin_ns, int64_t end_ns, SimSink* sink) {
  std::vector<Event> events;
  const int64_t base = o_.start_stamp_ns;
  const uint64_t seed = static_cast<uint64_t>(o_.seed) * 0x9E3779B97F4A7C15ULL;
  // IMU.
  for (;; ++next_imu_) {
    const int64_t t = Tick(next_imu_, layout_.imu.rate_hz, 0.0);
    if (t >= end_ns) break;
    const auto s = imu_->Sample(*truth_, layout_.lidars.front().T_imu_lidar.linear(), t);
    if (!s || Silent("imu", t)) continue;
    events.push_back({base + t + 500000, base + t + SecToNs(o_.imu_time_offset), *s});
  }
  // LiDARs: the scans that end in this chunk.
  for (size_t i = 0; i < layout_.lidars.size(); ++i) {
    const LidarSpec& spec = layout_.lidars[i];
    const std::string name = "lidar" + std::to_string(i);
    for (int64_t k = FirstTick(begin_ns, spec.rate_hz, spec.phase_s) - 1;; ++k) {
      const int64_t start = Tick(k, spec.rate_hz, spec.phase_s), stop = Tick(k + 1, spec.rate_hz, spec.phase_s);
      if (stop >= end_ns) break;
      if (stop < begin_ns || start < 0 || Silent(name, start)) continue;
      LidarScan scan = CastLidarScan(scene_, *truth_, spec, static_cast<int>(i), k, start, seed + i, o_.noise, o_.threads);
      const int64_t stamp = base + (spec.stamp_at_end ? stop : start) + SecToNs(o_.lidar_time_offset);
      const int64_t jitter = static_cast<int64_t>((seed + 31 * k + i) % 4000000);
      events.push_back({base + stop + 8000000 + jitter, stamp, std::move(scan)});
    }
  }
  // Camera.
  if (camera_) {
    const CameraSpec& spec = layout_.camera;
    for (int64_t k = std::max<int64_t>(0, FirstTick(begin_ns, spec.rate_hz, spec.phase_s));; ++k) {
      const int64_t t = Tick(k, spec.rate_hz, spec.phase_s);
      if (t >= end_ns) break;
      if (Silent("camera", t)) continue;
      ImageFrame frame = camera_->Render(scene_, *truth_, k, t, seed + 101, o_.noise, o_.threads);
      events.push_back({base + t + 15000000, base + t + SecToNs(o_.camera_time_offset), std::move(frame)});
    }
  }
  // Prism (NTU VIRAL's Leica): position only.
  if (layout_.prism) {
    for (int64_t k = std::max<int64_t>(0, FirstTick(begin_ns, layout_.prism->rate_hz, 0.0));; ++k) {
      const int64_t t = Tick(k, layout_.prism->rate_hz, 0.0);
      if (t >= end_ns) break;
      const spline::Pose pose = *truth_->PoseAt(t);
      events.push_back({base + t + 2000000, base + t, Eigen::Vector3d(pose.p_w_b + pose.q_w_b * layout_.prism->lever_arm)});
    }
  }
  std::stable_sort(events.begin(), events.end(), [](const Event& a, const Event& b) { return a.record_ns < b.record_ns; });
  for (const Event& e : events) {
    if (const auto* s = std::get_if<ImuSample>(&e.data)) sink->Imu(*s, e.stamp_ns, e.record_ns);
    if (const auto* s = std::get_if<LidarScan>(&e.data)) sink->Lidar(*s, e.stamp_ns, e.record_ns);
    if (const auto* s = std::get_if<ImageFrame>(&e.data)) sink->Image(*s, e.stamp_ns, e.record_ns);
    if (const auto* s = std::get_if<Eigen::Vector3d>(&e.data)) sink->Prism(*s, e.stamp_ns, e.record_ns);
  }
}

}  // namespace clic::sim
