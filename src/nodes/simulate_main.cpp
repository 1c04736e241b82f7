// clic_simulate: writes a simulated dataset (rosbag in a real dataset's layout, ground truth,
// calibration). See `clic_simulate --help` and scripts/simulate.
#include <yaml-cpp/yaml.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <unistd.h>

#include <Eigen/Geometry>

#include "clic/common/cli.h"
#include "clic/lidar/global_map.h"
#include "clic/ros/sim_bag_writer.h"

namespace {

using clic::ArgParser;
using clic::sim::SimulatorOptions;

/// The imperfections' options, their documentation and where each goes.
struct ImperfectionOption {
  const char* name;
  const char* doc;
  double clic::sim::Imperfections::*field;
  double max;
};
const std::vector<ImperfectionOption>& ImperfectionTable() {
  using I = clic::sim::Imperfections;
  static const std::vector<ImperfectionOption> table = {
      {"lidar-range-noise-per-m", "the range noise grows by this per m of range (m/m)", &I::lidar_range_noise_per_m, 0.1},
      {"lidar-beam-range-error", "each laser's ranges off by N(0, this) m", &I::lidar_beam_range_error, 1.0},
      {"lidar-mixed-pixels", "probability of a return between the surfaces at a depth edge", &I::lidar_mixed_pixels, 1.0},
      {"imu-vibration", "vibration RMS (m/s^2; drone 100-250 Hz, else 20-80 Hz at half of it)", &I::imu_vibration, 50.0},
      {"imu-scale-error", "scale factors off by N(0, this)", &I::imu_scale_error, 0.1},
      {"imu-misalignment", "axes misaligned by N(0, this) rad", &I::imu_misalignment, 0.1},
      {"imu-bias-drift", "slow accelerometer bias drift N(0, this) m/s^2 (gyro / 20 rad/s)", &I::imu_bias_drift, 1.0},
      {"camera-exposure", "auto-exposure gain swinging +-this over 3-8 s", &I::camera_exposure, 0.9},
      {"camera-blur", "blur of up to this Gaussian sigma per frame (px)", &I::camera_blur_px, 10.0},
      {"terrain", "uneven ground: heights within +-this (m), waves 8-40 m long; vehicles and walkers follow it", &I::terrain_amplitude, 2.0},
      {"vegetation", "tree crowns and hedges as volumes of leaves, this many per m of ray (0: solid crowns)", &I::vegetation_density, 50.0},
      {"cars", "this many cars 4 m beside the route, 3-8 m/s back and forth", &I::cars, 100.0},
      {"people", "this many pedestrians 2-4 m beside the route, 1-1.6 m/s back and forth", &I::people, 200.0},
  };
  return table;
}

ArgParser MakeParser() {
  ArgParser p("clic_simulate", "Simulates a LiDAR-inertial-camera dataset with exact ground truth.");
  p.Option("layout", "dataset layout: lvi, viral or ncd", {}, true);
  p.Option("scene", "hall, campus, open_field, streets (for the hairpin motion: a false loop), tunnel or highway (for the straight motion), corridor (for drone_straight)", {}, true);
  p.Option("motion", "vehicle, handheld, drone, hairpin (out, U-turn, back 12 m aside), straight (along +x, 5 m/s), drone_straight (a drone along +x, 1.5 m/s) or replay:FILE (TUM)", {},
           true);
  p.Option("out", "output folder (created)", {}, true);
  p.Option("duration", "seconds, including 2 s standing still at the start", std::string("60"));
  p.Option("seed", "random seed of scene, motion and noise", std::string("1"));
  p.Option("lidars", "number of LiDARs (default: all of the layout's)", std::string("-1"));
  p.Flag("no-camera", "do not render the camera");
  p.Flag("noise-free", "exact IMU (zero bias), exact ranges, noiseless images");
  p.Option("bias-scale", "scale of the random initial IMU biases", std::string("1"));
  p.Option("imu-offset", "IMU clock offset (s): IMU stamps = true time + offset", std::string("0"));
  p.Option("camera-offset", "camera clock offset (s)", std::string("0"));
  p.Option("lidar-offset", "LiDAR clock offset (s)", std::string("0"));
  p.Repeated("dropout", "SENSOR:START:DURATION, sensor imu, camera, lidar, lidar0 or lidar1");
  p.Option("speed", "cruise speed in m/s (0: the motion's default)", std::string("0"));
  p.Option("shake", "handheld shaking scale (1: up to ~3 rad/s)", std::string("1"));
  p.Option("jitter", "high-frequency jitter on any motion (0: none; 1: six 4-16 Hz terms of up to 0.25 rad/s per axis, "
           "six 6-20 Hz terms of up to 1.5 m/s^2)", std::string("0"));
  p.Option("laps", "vehicle and handheld: drive the closed loop this many times (a loop of 1/laps the length)",
           std::string("1"));
  p.Option("still", "seconds standing still at the start", std::string("2"));
  p.Option("lidar-beam-error", "LiDAR intrinsic miscalibration: each laser's elevation off by N(0, this) degrees, "
           "its points reported along the nominal one (0: exact)", std::string("0"));
  p.Option("imperfections", "none, or realistic: a dataset-like mix of the imperfections below (each of them "
           "overrides the mix; docs/simulator.md)", std::string("none"));
  for (const ImperfectionOption& o : ImperfectionTable()) p.Option(o.name, o.doc, std::string(""));
  p.Option("lidar-lever-arm", "X,Y,Z: the translation of every LiDAR's T_imu_lidar (m, IMU frame) instead of the "
           "layout's (its rotation stays)", std::string(""));
  p.Option("clearance", "open_field: only ground within this distance of the path (m; 0: LiDAR range + 10)",
           std::string("0"));
  p.Option("threads", "worker threads for ray casting", std::string("2"));
  p.Option("start-stamp", "header stamp (s) of the first instant", std::string("1600000000"));
  p.Option("check-map", "RUN: instead of simulating, score RUN/map.pcd (aligned by RUN/trajectory.tum to the "
           "ground truth in --out) against the world of these options: the shares of points on static surfaces, "
           "where moving objects went, and elsewhere (scripts/check_map)", std::string(""));
  return p;
}

bool ParseImperfections(const ArgParser& p, SimulatorOptions* o, std::string* error) {
  const std::string preset = p.Get("imperfections");
  if (preset == "realistic") {
    o->imperfections = clic::sim::RealisticImperfections(o->scene);
    if (p.Get("lidar-beam-error") == "0") o->lidar_beam_error_deg = 0.05;
  } else if (preset != "none") {
    *error = "--imperfections: '" + preset + "' is not none or realistic";
    return false;
  }
  for (const ImperfectionOption& opt : ImperfectionTable()) {
    if (p.Get(opt.name).empty()) continue;
    double v = 0.0;
    if (!p.GetDouble(opt.name, &v, error)) return false;
    if (!(v >= 0.0 && v <= opt.max)) {
      *error = std::string("--") + opt.name + ": " + p.Get(opt.name) + " is not between 0 and " + std::to_string(opt.max);
      return false;
    }
    o->imperfections.*opt.field = v;
  }
  return true;
}

bool ParseDropout(const std::string& text, clic::sim::Dropout* d) {
  const size_t a = text.find(':'), b = text.rfind(':');
  if (a == std::string::npos || a == b) return false;
  d->sensor = text.substr(0, a);
  try {
    d->start_s = std::stod(text.substr(a + 1, b - a - 1));
    d->duration_s = std::stod(text.substr(b + 1));
  } catch (const std::exception&) {
    return false;
  }
  return true;
}

bool ToOptions(const ArgParser& p, SimulatorOptions* o, std::string* error) {
  o->layout = p.Get("layout");
  if (!clic::sim::ParseScenePreset(p.Get("scene"), &o->scene)) {
    *error = "--scene: '" + p.Get("scene") + "' is not hall, campus, open_field, streets, tunnel, corridor or highway";
    return false;
  }
  if (!clic::sim::ParseMotion(p.Get("motion"), &o->motion)) {
    *error = "--motion: '" + p.Get("motion") + "' is not vehicle, handheld, drone, hairpin, straight, drone_straight or replay:FILE";
    return false;
  }
  int64_t seed, lidars, threads, laps;
  double start_stamp;
  if (!p.GetDouble("duration", &o->motion.duration_s, error) || !p.GetInt("seed", &seed, error) ||
      !p.GetInt("lidars", &lidars, error) || !p.GetDouble("bias-scale", &o->bias_scale, error) ||
      !p.GetDouble("imu-offset", &o->imu_time_offset, error) ||
      !p.GetDouble("camera-offset", &o->camera_time_offset, error) ||
      !p.GetDouble("lidar-offset", &o->lidar_time_offset, error) || !p.GetDouble("speed", &o->motion.speed, error) ||
      !p.GetDouble("shake", &o->motion.shake, error) || !p.GetDouble("jitter", &o->motion.jitter, error) || !p.GetInt("laps", &laps, error) ||
      !p.GetDouble("still", &o->motion.still_s, error) ||
      !p.GetDouble("clearance", &o->open_field_clearance, error) ||
      !p.GetDouble("lidar-beam-error", &o->lidar_beam_error_deg, error) ||
      !p.GetInt("threads", &threads, error) || !p.GetDouble("start-stamp", &start_stamp, error)) {
    return false;
  }
  if (!ParseImperfections(p, o, error)) return false;
  if (!(o->lidar_beam_error_deg >= 0.0 && o->lidar_beam_error_deg <= 5.0)) {
    *error = "--lidar-beam-error: " + std::to_string(o->lidar_beam_error_deg) + " is not between 0 and 5 degrees";
    return false;
  }
  if (!(o->motion.jitter >= 0.0 && o->motion.jitter <= 10.0)) {
    *error = "--jitter: " + std::to_string(o->motion.jitter) + " is not between 0 and 10";
    return false;
  }
  if (laps < 1 || laps > 1000) {
    *error = "--laps: " + std::to_string(laps) + " is not between 1 and 1000";
    return false;
  }
  if (!p.Get("lidar-lever-arm").empty()) {
    Eigen::Vector3d t;
    char c1 = 0, c2 = 0, rest = 0;
    if (std::sscanf(p.Get("lidar-lever-arm").c_str(), "%lf%c%lf%c%lf %c", &t.x(), &c1, &t.y(), &c2, &t.z(), &rest) != 5 ||
        c1 != ',' || c2 != ',' || !t.allFinite() || t.norm() > 10.0) {
      *error = "--lidar-lever-arm: '" + p.Get("lidar-lever-arm") + "' is not X,Y,Z in metres (at most 10 m)";
      return false;
    }
    o->lidar_lever_arm = t;
  }
  o->motion.laps = static_cast<int>(laps);
  o->seed = static_cast<uint32_t>(seed);
  o->num_lidars = static_cast<int>(lidars);
  o->threads = static_cast<int>(std::max<int64_t>(1, threads));
  o->start_stamp_ns = clic::SecToNs(start_stamp);
  o->camera = !p.FlagSet("no-camera");
  o->noise = !p.FlagSet("noise-free");
  for (const std::string& text : p.All("dropout")) {
    clic::sim::Dropout d;
    if (!ParseDropout(text, &d)) {
      *error = "--dropout: '" + text + "' is not SENSOR:START:DURATION";
      return false;
    }
    o->dropouts.push_back(d);
  }
  return true;
}

std::vector<double> RowMajor(const Eigen::Isometry3d& T) {
  std::vector<double> v;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) v.push_back(T.matrix()(r, c));
  }
  return v;
}

std::vector<double> Vec(const Eigen::Vector3d& x) { return {x.x(), x.y(), x.z()}; }

/// The sensors exactly as simulated (extrinsics T_imu_sensor: sensor -> IMU, 4x4 row-major).
void WriteCalibration(const clic::sim::Simulator& sim, const std::string& path) {
  const auto& l = sim.Layout();
  const auto& o = sim.Options();
  YAML::Emitter y;
  y << YAML::BeginMap << YAML::Key << "layout" << YAML::Value << l.name;
  y << YAML::Key << "gravity" << YAML::Value << YAML::Flow << Vec(clic::sim::Gravity());
  y << YAML::Key << "T_platform_imu" << YAML::Value << YAML::Flow << RowMajor(l.T_platform_imu);
  y << YAML::Key << "imu" << YAML::Value << YAML::BeginMap << YAML::Key << "topic" << YAML::Value << l.imu.topic
    << YAML::Key << "frame_id" << YAML::Value << l.imu.frame_id << YAML::Key << "rate_hz" << YAML::Value << l.imu.rate_hz
    << YAML::Key << "gyro_noise_density" << YAML::Value << l.imu.gyro_noise << YAML::Key << "gyro_random_walk"
    << YAML::Value << l.imu.gyro_walk << YAML::Key << "accel_noise_density" << YAML::Value << l.imu.accel_noise
    << YAML::Key << "accel_random_walk" << YAML::Value << l.imu.accel_walk << YAML::Key << "initial_gyro_bias"
    << YAML::Value << YAML::Flow << Vec(sim.InitialGyroBias()) << YAML::Key << "initial_accel_bias" << YAML::Value
    << YAML::Flow << Vec(sim.InitialAccelBias()) << YAML::Key << "time_offset" << YAML::Value << o.imu_time_offset
    << YAML::Key << "noise" << YAML::Value << o.noise << YAML::EndMap;
  y << YAML::Key << "lidars" << YAML::Value << YAML::BeginSeq;
  for (const auto& s : l.lidars) {
    y << YAML::BeginMap << YAML::Key << "topic" << YAML::Value << s.topic << YAML::Key << "frame_id" << YAML::Value
      << s.frame_id << YAML::Key << "model" << YAML::Value << clic::sim::LidarModelName(s.model) << YAML::Key
      << "rate_hz" << YAML::Value << s.rate_hz << YAML::Key << "stamp" << YAML::Value
      << (s.stamp_at_end ? "scan_end" : "scan_start") << YAML::Key << "T_imu_lidar" << YAML::Value << YAML::Flow
      << RowMajor(s.T_imu_lidar) << YAML::Key << "range_noise" << YAML::Value << s.range_noise << YAML::Key
      << "max_range" << YAML::Value << s.max_range << YAML::Key << "time_offset" << YAML::Value << o.lidar_time_offset
      << YAML::EndMap;
  }
  y << YAML::EndSeq;
  if (o.camera) {
    const auto& c = l.camera;
    y << YAML::Key << "camera" << YAML::Value << YAML::BeginMap << YAML::Key << "topic" << YAML::Value << c.topic
      << YAML::Key << "frame_id" << YAML::Value << c.frame_id << YAML::Key << "model" << YAML::Value << c.params.model
      << YAML::Key << "width" << YAML::Value << c.params.width << YAML::Key << "height" << YAML::Value
      << c.params.height << YAML::Key << "intrinsics" << YAML::Value << YAML::Flow << c.params.intrinsics
      << YAML::Key << "rate_hz" << YAML::Value << c.rate_hz << YAML::Key << "compressed" << YAML::Value
      << c.compressed << YAML::Key << "T_imu_cam" << YAML::Value << YAML::Flow << RowMajor(c.T_imu_cam) << YAML::Key
      << "time_offset" << YAML::Value << o.camera_time_offset << YAML::EndMap;
  }
  if (l.prism) {
    y << YAML::Key << "prism" << YAML::Value << YAML::BeginMap << YAML::Key << "topic" << YAML::Value
      << l.prism->topic << YAML::Key << "lever_arm" << YAML::Value << YAML::Flow << Vec(l.prism->lever_arm)
      << YAML::EndMap;
  }
  y << YAML::EndMap;
  std::ofstream(path) << y.c_str() << "\n";
}

/// The IMU pose at truth_rate_hz, stamped in the bag's clock (true time + start stamp).
void WriteTruth(const clic::sim::Simulator& sim, const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  std::fprintf(f, "# timestamp tx ty tz qx qy qz qw  (IMU frame in the world frame, z up)\n");
  const auto& truth = sim.GroundTruth();
  const int64_t step = std::llround(1e9 / sim.Options().truth_rate_hz);
  for (int64_t t = truth.MinTimeNs(); t <= truth.MaxTimeNs(); t += step) {
    const auto p = *truth.PoseAt(t);
    const int64_t stamp = sim.Options().start_stamp_ns + t;
    std::fprintf(f, "%ld.%09ld %.9f %.9f %.9f %.12f %.12f %.12f %.12f\n", stamp / 1000000000, stamp % 1000000000,
                 p.p_w_b.x(), p.p_w_b.y(), p.p_w_b.z(), p.q_w_b.x(), p.q_w_b.y(), p.q_w_b.z(), p.q_w_b.w());
  }
  std::fclose(f);
}

void WriteSummary(const clic::sim::Simulator& sim, const ArgParser& args, const clic::ros_shell::SimBagWriter& bag,
                  double seconds, const std::string& path) {
  YAML::Emitter y;
  y << YAML::BeginMap << YAML::Key << "command" << YAML::Value << YAML::BeginMap;
  for (const char* k : {"layout", "scene", "motion", "duration", "seed", "lidars", "bias-scale", "imu-offset",
                        "camera-offset", "lidar-offset", "speed", "shake", "jitter", "laps", "still", "clearance", "lidar-beam-error",
                        "lidar-lever-arm", "imperfections", "start-stamp"}) {
    y << YAML::Key << k << YAML::Value << args.Get(k);
  }
  for (const ImperfectionOption& o : ImperfectionTable()) {
    if (!args.Get(o.name).empty()) y << YAML::Key << o.name << YAML::Value << args.Get(o.name);
  }
  y << YAML::Key << "no-camera" << YAML::Value << args.FlagSet("no-camera") << YAML::Key << "noise-free"
    << YAML::Value << args.FlagSet("noise-free") << YAML::Key << "dropout" << YAML::Value << YAML::Flow
    << args.All("dropout") << YAML::EndMap;
  y << YAML::Key << "scene" << YAML::Value << sim.GetScene().Summary();
  y << YAML::Key << "duration_s" << YAML::Value << sim.DurationS();
  y << YAML::Key << "generation_s" << YAML::Value << seconds;
  y << YAML::Key << "messages" << YAML::Value << YAML::BeginMap;
  for (const auto& [topic, n] : bag.Counts()) y << YAML::Key << topic << YAML::Value << n;
  y << YAML::EndMap << YAML::EndMap;
  std::ofstream(path) << y.c_str() << "\n";
}

/// TUM file: time (s) -> pose.
std::vector<std::pair<double, Eigen::Isometry3d>> ReadTum(const std::string& path) {
  std::vector<std::pair<double, Eigen::Isometry3d>> out;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    double t, x, y, z, qx, qy, qz, qw;
    if (std::sscanf(line.c_str(), "%lf %lf %lf %lf %lf %lf %lf %lf", &t, &x, &y, &z, &qx, &qy, &qz, &qw) != 8) continue;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::Quaterniond(qw, qx, qy, qz).normalized().toRotationMatrix();
    T.translation() = Eigen::Vector3d(x, y, z);
    out.emplace_back(t, T);
  }
  return out;
}

/// The map's points in the simulator's world: the estimate aligned to the truth (rigid, on the
/// positions at the estimate's times), then each point classified.
int CheckMap(const clic::sim::Simulator& sim, const std::filesystem::path& run, const std::filesystem::path& seq) {
  std::vector<Eigen::Vector3f> points;
  const std::string map_path = std::filesystem::exists(run / "map.pcd") ? (run / "map.pcd").string() : (run / "map_0.pcd").string();
  if (!clic::lidar::ReadPcd(map_path, &points)) {
    std::cerr << "clic_simulate: cannot read " << map_path << "\n";
    return 1;
  }
  const auto est = ReadTum((run / "trajectory.tum").string());
  const auto truth = ReadTum((seq / "ground_truth.tum").string());
  if (est.size() < 10 || truth.size() < 10) {
    std::cerr << "clic_simulate: too few poses in " << (run / "trajectory.tum") << " or " << (seq / "ground_truth.tum") << "\n";
    return 1;
  }
  Eigen::Matrix3Xd src(3, est.size()), dst(3, est.size());
  size_t j = 0;
  for (size_t i = 0; i < est.size(); ++i) {
    while (j + 1 < truth.size() && truth[j + 1].first <= est[i].first) ++j;
    src.col(i) = est[i].second.translation();
    dst.col(i) = truth[j].second.translation();
  }
  const Eigen::Matrix4d T_gt_est = Eigen::umeyama(src, dst, false);
  const clic::sim::Scene& scene = sim.GetScene();
  size_t on_static = 0, on_movers = 0, on_cars = 0;
  for (const Eigen::Vector3f& pf : points) {
    const Eigen::Vector3d p = (T_gt_est * pf.cast<double>().homogeneous()).head<3>();
    if (scene.DistanceToSurface(p) <= 0.15) {
      ++on_static;
      continue;
    }
    for (const clic::sim::Mover& m : scene.Movers()) {
      if (m.Sweeps(p, scene.GetTerrain(), 0.25)) {
        ++on_movers;
        on_cars += m.body.shape == clic::sim::Shape::kBox;
        break;
      }
    }
  }
  const double n = std::max<size_t>(1, points.size());
  std::printf("%s: %zu points: %.2f %% within 0.15 m of static surfaces, %.2f %% where moving objects went (cars %.2f %%), "
              "%.2f %% elsewhere\n", map_path.c_str(), points.size(), 100.0 * on_static / n, 100.0 * on_movers / n, 100.0 * on_cars / n,
              100.0 * (points.size() - on_static - on_movers) / n);
  return 0;
}

int Run(const ArgParser& args) {
  SimulatorOptions options;
  std::string error;
  if (!ToOptions(args, &options, &error)) {
    std::cerr << "clic_simulate: " << error << "\n";
    return 2;
  }
  const auto start = std::chrono::steady_clock::now();
  clic::sim::Simulator sim;
  if (!sim.Init(options, &error)) {
    std::cerr << "clic_simulate: " << error << "\n";
    return 1;
  }
  const std::filesystem::path out = args.Get("out");
  if (!args.Get("check-map").empty()) return CheckMap(sim, args.Get("check-map"), out);
  std::filesystem::create_directories(out);
  std::cerr << "clic_simulate: " << options.layout << ", " << sim.GetScene().Summary() << ", " << sim.DurationS()
            << " s\n";
  clic::ros_shell::SimBagWriter bag((out / "sequence.bag").string(), sim.Layout());
  // On a terminal the progress line rewrites itself; in a log it is one line per 10 %.
  const bool tty = isatty(fileno(stderr));
  int next_decile = 1;
  sim.Run(&bag, [&](double f) {
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (tty) {
      std::fprintf(stderr, "\rclic_simulate: %5.1f %% of %.0f s simulated, %.0f s elapsed", 100.0 * f, sim.DurationS(), el);
    } else if (f * 10.0 >= next_decile) {
      std::fprintf(stderr, "clic_simulate: %3.0f %% of %.0f s simulated, %.0f s elapsed\n", 100.0 * f, sim.DurationS(), el);
      next_decile = static_cast<int>(f * 10.0) + 1;
    }
  });
  bag.Close();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::fprintf(stderr, "%sclic_simulate: wrote %s in %.1f s\n", tty ? "\n" : "", out.c_str(), seconds);
  WriteTruth(sim, (out / "ground_truth.tum").string());
  WriteCalibration(sim, (out / "calibration.yaml").string());
  WriteSummary(sim, args, bag, seconds, (out / "simulation.yaml").string());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  ArgParser args = MakeParser();
  std::string error;
  if (!args.Parse(argc, argv, &error)) {
    std::cerr << "clic_simulate: " << error << "\n\n" << args.Usage();
    return 2;
  }
  if (args.HelpRequested()) {
    std::cout << args.Usage();
    return 0;
  }
  return Run(args);
}
