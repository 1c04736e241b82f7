#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <tuple>

#include "clic/sim/simulator.h"

namespace clic::sim {
namespace {

SimulatorOptions Options(const std::string& layout, ScenePreset scene, MotionKind motion, double duration, bool noise,
                         bool camera) {
  SimulatorOptions o;
  o.layout = layout;
  o.scene = scene;
  o.motion.kind = motion;
  o.motion.duration_s = duration;
  o.noise = noise;
  o.camera = camera;
  o.seed = 5;
  return o;
}

Simulator MakeSim(const std::string& layout, ScenePreset scene, MotionKind motion, double duration, bool noise,
                  bool camera = false) {
  const SimulatorOptions o = Options(layout, scene, motion, duration, noise, camera);
  Simulator sim;
  std::string error;
  EXPECT_TRUE(sim.Init(o, &error)) << error;
  return sim;
}

/// Collects what the simulator emits.
class Recorder : public SimSink {
 public:
  void Imu(const ImuSample& s, int64_t stamp, int64_t) override {
    imu.push_back(s);
    imu_stamps.push_back(stamp);
  }
  void Lidar(const LidarScan& scan, int64_t stamp, int64_t) override {
    scans.push_back(scan);
    scan_stamps.push_back(stamp);
  }
  void Image(const ImageFrame& f, int64_t, int64_t) override { images.push_back(f); }
  void Prism(const Eigen::Vector3d& p, int64_t, int64_t) override { prism.push_back(p); }
  std::vector<ImuSample> imu;
  std::vector<int64_t> imu_stamps, scan_stamps;
  std::vector<LidarScan> scans;
  std::vector<ImageFrame> images;
  std::vector<Eigen::Vector3d> prism;
};

TEST(Motion, EverySequenceStartsStillAndShakyHandheldReachesThreeRadPerSecond) {
  for (MotionKind kind : {MotionKind::kVehicle, MotionKind::kHandheld, MotionKind::kDrone}) {
    const Simulator sim = MakeSim("ncd", ScenePreset::kCampus, kind, 20.0, false);
    const auto& gt = sim.GroundTruth();
    double max_rate = 0.0;
    for (int64_t t = 0; t <= gt.MaxTimeNs(); t += 5000000) {
      const double w = gt.AngularVelocity(t)->norm(), v = gt.Velocity(t)->norm();
      if (t < 2000000000) {
        EXPECT_LT(w, 1e-3) << "t " << t;
        EXPECT_LT(v, 1e-3) << "t " << t;
      }
      max_rate = std::max(max_rate, w);
    }
    if (kind == MotionKind::kHandheld) {
      EXPECT_GT(max_rate, 2.0);
      EXPECT_LT(max_rate, 4.5);
    }
    EXPECT_GT(NsToSec(gt.MaxTimeNs()), 19.9);
  }
}

TEST(Motion, ReplayFollowsTheRecordedTrajectoryAfterAStillStart) {
  // A recorded helix (200 Hz, Unix stamps, body z up) written as TUM.
  const std::string path = ::testing::TempDir() + "clic_replay_helix.tum";
  {
    std::ofstream out(path);
    out << "# timestamp tx ty tz qx qy qz qw\n";
    out.setf(std::ios::fixed);
    out.precision(9);
    for (int k = 0; k <= 6000; ++k) {
      const double t = k * 0.005;
      const Eigen::Quaterniond q(Eigen::AngleAxisd(0.3 * t, Eigen::Vector3d::UnitZ()));
      out << 1403636580.0 + t << ' ' << 3.0 * std::cos(0.3 * t) + 7.0 << ' ' << 3.0 * std::sin(0.3 * t) - 2.0 << ' '
          << 1.0 + 0.1 * t << ' ' << q.x() << ' ' << q.y() << ' ' << q.z() << ' ' << q.w() << '\n';
    }
  }
  MotionOptions o;
  ASSERT_TRUE(ParseMotion("replay:" + path, &o));
  o.duration_s = 20.0;
  std::string error;
  const auto poses = GeneratePlatformMotion(o, 100.0, &error);
  ASSERT_FALSE(poses.empty()) << error;
  // After the ramp the replay runs at real speed, 1 s behind (half the 2 s ramp) plus the still time:
  // recording time m = t - 3. Compare displacements from t = 6 s (the replay is re-centred).
  auto recorded = [](double m) { return Eigen::Vector3d(3.0 * std::cos(0.3 * m), 3.0 * std::sin(0.3 * m), 1.0 + 0.1 * m); };
  const Eigen::Vector3d ref = poses[600].p_w_b;  // t = 6 s at 100 Hz
  double worst = 0.0;
  for (const auto& p : poses) {
    const double t = NsToSec(p.t_ns);
    if (t < 2.0) {
      EXPECT_LT((p.p_w_b - poses.front().p_w_b).norm(), 1e-9);
    }
    if (t < 6.0) continue;
    worst = std::max(worst, ((p.p_w_b - ref) - (recorded(t - 3.0) - recorded(3.0))).norm());
  }
  RecordProperty("worst_displacement_error_m", ::testing::PrintToString(worst));
  // Measured: 3.1e-8 m (a helix is nearly exact for the 0.1 s smoothing spline); bound 1e-6 m.
  EXPECT_LT(worst, 1e-6);
  EXPECT_FALSE(ParseMotion("replay:", &o));
  MotionOptions too_long = o;
  too_long.duration_s = 40.0;  // the recording covers 30 s
  EXPECT_TRUE(GeneratePlatformMotion(too_long, 100.0, &error).empty());
  EXPECT_NE(error.find("shorten --duration"), std::string::npos) << error;
}

TEST(Motion, OneLapGivesTheSequencesOfEarlierVersions) {
  // Poses of seed 1, 60 s, at 100 Hz, printed by the code before `laps` existed.
  struct Expected {
    MotionKind kind;
    int k;
    double p[3], q[4];  // q: w x y z
  };
  const Expected expected[] = {
      {MotionKind::kVehicle, 1000, {-10.970516550807712, 13.575355440491128, 0.80235114100916993},
       {0.21070405445155682, -0.0014010328840115673, 0.00027989133071356623, 0.97754885310422024}},
      {MotionKind::kVehicle, 3150, {-53.088454910411208, 0.4005495763085164, 0.79876393202250051},
       {0.81292613636767752, -0.0018430224575841157, 0.0024809920434087011, -0.58235860494803493}},
      {MotionKind::kVehicle, 6000, {-0.10072891591440936, 1.4530088024264129, 0.8023511410091696},
       {0.65939560422936916, 0.0022413310520776612, -0.0034836485245878929, 0.75178472833056231}},
      {MotionKind::kHandheld, 1000, {-5.8259238647941975, 7.1375607320013819, 1.4249137394559432},
       {0.21237165726090407, -0.032089525428465999, -0.046646843326202038, 0.97554734050056935}},
      {MotionKind::kHandheld, 3150, {-27.534706326813836, 0.070597307947472682, 1.4263522136494111},
       {0.84945933927523276, -0.03577711675703716, 0.0097648028366285177, -0.52634919726375573}},
      {MotionKind::kHandheld, 6000, {-0.051976997698812574, 0.56052839428073498, 1.3748118639043987},
       {0.64949345669156056, -0.039478904158120082, 0.024145203678060813, 0.75895762396899813}},
  };
  for (const Expected& e : expected) {
    MotionOptions o;
    o.kind = e.kind;
    o.duration_s = 60.0;
    std::string error;
    const auto poses = GeneratePlatformMotion(o, 100.0, &error);
    ASSERT_EQ(poses.size(), 6001u) << error;
    const spline::TimedPose& p = poses[e.k];
    EXPECT_EQ(p.p_w_b, Eigen::Vector3d(e.p[0], e.p[1], e.p[2])) << e.k;
    EXPECT_EQ(p.q_w_b.coeffs(), Eigen::Quaterniond(e.q[0], e.q[1], e.q[2], e.q[3]).coeffs()) << e.k;
  }
}

TEST(Motion, EveryLapEndsAtTheStart) {
  for (MotionKind kind : {MotionKind::kVehicle, MotionKind::kHandheld}) {
    for (int laps : {2, 3}) {
      MotionOptions o;
      o.kind = kind;
      o.duration_s = 60.0;
      o.laps = laps;
      std::string error;
      const auto poses = GeneratePlatformMotion(o, 100.0, &error);
      ASSERT_EQ(poses.size(), 6001u) << error;
      // Motion time m = t - 3 s after the 2 s still and 2 s ramp: 57 s in all, 57 / laps per lap.
      double worst = 0.0, worst_angle = 0.0;
      for (int lap = 1; lap <= laps; ++lap) {
        const spline::TimedPose& p = poses[static_cast<size_t>(std::llround(100.0 * (3.0 + 57.0 * lap / laps)))];
        worst = std::max(worst, (p.p_w_b - poses.front().p_w_b).norm());
        worst_angle = std::max(worst_angle, p.q_w_b.angularDistance(poses.front().q_w_b));
      }
      const std::string name = std::to_string(static_cast<int>(kind)) + "_" + std::to_string(laps);
      RecordProperty("worst_return_m_" + name, ::testing::PrintToString(worst));
      RecordProperty("worst_return_rad_" + name, ::testing::PrintToString(worst_angle));
      // Measured: vehicle 3.8e-3 m (the suspension; horizontally 1e-12 m), handheld 3.4e-2 m (the
      // sway and bob); bound 0.05 m. The vehicle's attitude returns up to its vibration (8.3e-3
      // rad); the handheld's shaking does not repeat per lap.
      EXPECT_LT(worst, 0.05) << name;
      if (kind == MotionKind::kVehicle) {
        EXPECT_LT(worst_angle, 0.02) << name;
      }
      // Halfway through a lap the platform is far from the start.
      const spline::TimedPose& half = poses[static_cast<size_t>(std::llround(100.0 * (3.0 + 28.5 / laps)))];
      EXPECT_GT((half.p_w_b - poses.front().p_w_b).norm(), 5.0) << name;
    }
  }
  MotionOptions o;
  o.kind = MotionKind::kVehicle;
  o.laps = 0;
  std::string error;
  EXPECT_TRUE(GeneratePlatformMotion(o, 100.0, &error).empty());
  EXPECT_NE(error.find("laps"), std::string::npos) << error;
  o.kind = MotionKind::kDrone;
  o.laps = 2;
  error.clear();
  EXPECT_TRUE(GeneratePlatformMotion(o, 100.0, &error).empty());
  EXPECT_NE(error.find("laps"), std::string::npos) << error;
}

TEST(Motion, HairpinComesBackTwelveMetresAsideWithoutRevisitingAPlace) {
  MotionOptions o;
  ASSERT_TRUE(ParseMotion("hairpin", &o));
  o.duration_s = 50.0;
  std::string error;
  const auto poses = GeneratePlatformMotion(o, 20.0, &error);
  ASSERT_EQ(poses.size(), 1001u) << error;
  // The lanes: out along y = 0 heading +x, back along y = -12 heading -x, to x = 0 at the end.
  double first_end = 0.0, second_start = 0.0;
  for (const spline::TimedPose& p : poses) {
    const Eigen::Vector3d forward = p.q_w_b * Eigen::Vector3d::UnitX();
    const double yaw = std::atan2(forward.y(), forward.x());
    if (std::abs(p.p_w_b.y()) < 1e-9) {
      first_end = std::max(first_end, p.p_w_b.x());
      EXPECT_NEAR(yaw, 0.0, 0.01);
    }
    if (std::abs(p.p_w_b.y() + 12.0) < 1e-6) {
      second_start = std::max(second_start, p.p_w_b.x());
      EXPECT_NEAR(std::abs(yaw), M_PI, 0.01);
    }
    EXPECT_NEAR(p.p_w_b.z(), 0.8, 0.005);
  }
  EXPECT_GT(first_end, 20.0);
  EXPECT_NEAR(second_start, first_end, 0.3);  // the U-turn is symmetric
  EXPECT_NEAR(poses.back().p_w_b.x(), 0.0, 1e-6);
  EXPECT_NEAR(poses.back().p_w_b.y(), -12.0, 1e-6);
  // Poses more than 30 m apart along the path (the U-turn is 21.7 m long) are at least 12 m apart,
  // the lanes' spacing, and the return lane passes that close.
  std::vector<double> along(poses.size(), 0.0);
  for (size_t i = 1; i < poses.size(); ++i) along[i] = along[i - 1] + (poses[i].p_w_b - poses[i - 1].p_w_b).norm();
  double closest = 1e9;
  for (size_t i = 0; i < poses.size(); ++i) {
    for (size_t j = i + 1; j < poses.size(); ++j) {
      if (along[j] - along[i] > 30.0) closest = std::min(closest, (poses[j].p_w_b - poses[i].p_w_b).head<2>().norm());
    }
  }
  EXPECT_NEAR(closest, 12.0, 0.1);
  o.duration_s = 20.0;  // 2 * 20 m + 21.7 m need 24.7 s of motion at 2.5 m/s
  EXPECT_TRUE(GeneratePlatformMotion(o, 20.0, &error).empty());
  EXPECT_NE(error.find("hairpin"), std::string::npos) << error;
}

TEST(Motion, HairpinTurnsWithoutAngularAccelerationSpikes) {
  const Simulator sim = MakeSim("lvi", ScenePreset::kStreets, MotionKind::kHairpin, 50.0, false);
  const auto& gt = sim.GroundTruth();
  double max_rate = 0.0, max_acc = 0.0;
  const int64_t h = 5000000;
  for (int64_t t = h; t + h <= gt.MaxTimeNs(); t += h) {
    max_rate = std::max(max_rate, gt.AngularVelocity(t)->norm());
    max_acc = std::max(max_acc, (*gt.AngularVelocity(t + h) - *gt.AngularVelocity(t - h)).norm() / NsToSec(2 * h));
  }
  RecordProperty("max_angular_rate", ::testing::PrintToString(max_rate));
  RecordProperty("max_angular_acceleration", ::testing::PrintToString(max_acc));
  // Measured: 0.43 rad/s in the U-turn (2.5 m/s on the 5.96 m arc, plus the vibration) and
  // 0.82 rad/s^2, mostly the suspension's vibration; the curvature ramp alone gives 0.5 rad/s^2
  // (a half circle straight off the lane would step the yaw rate by 0.42 rad/s).
  EXPECT_NEAR(max_rate, 2.5 / 5.96, 0.05);
  EXPECT_LT(max_acc, 2.0);
}

/// Integrates noise-free IMU samples (midpoint on SO(3), trapezoid on velocity/position) from
/// the ground-truth initial state and compares with the ground truth at the end.
TEST(Imu, NoiseFreeSamplesIntegrateToTheGroundTruth) {
  Simulator sim = MakeSim("viral", ScenePreset::kHall, MotionKind::kDrone, 10.0, false);
  Recorder rec;
  sim.Run(&rec);
  const auto& gt = sim.GroundTruth();
  ASSERT_GT(rec.imu.size(), 3800u);
  Eigen::Quaterniond q = *gt.Rotation(rec.imu.front().t_ns);
  Eigen::Vector3d v = *gt.Velocity(rec.imu.front().t_ns), p = *gt.Position(rec.imu.front().t_ns);
  for (size_t k = 1; k < rec.imu.size(); ++k) {
    const ImuSample &a = rec.imu[k - 1], &b = rec.imu[k];
    const double dt = NsToSec(b.t_ns - a.t_ns);
    const Eigen::Vector3d acc_a = q * a.accel + Gravity();
    const Eigen::Quaterniond q_next = (q * so3::Exp((0.5 * dt * (a.gyro + b.gyro)).eval())).normalized();
    const Eigen::Vector3d acc_b = q_next * b.accel + Gravity();
    p += v * dt + dt * dt / 6.0 * (2.0 * acc_a + acc_b);
    v += 0.5 * dt * (acc_a + acc_b);
    q = q_next;
  }
  const int64_t t_end = rec.imu.back().t_ns;
  RecordProperty("position_error_m", ::testing::PrintToString((p - *gt.Position(t_end)).norm()));
  RecordProperty("rotation_error_rad", ::testing::PrintToString(so3::Minus(q, *gt.Rotation(t_end)).norm()));
  // Measured: 9.4e-6 m and 4.7e-8 rad after 10 s of flight at 385 Hz (integration error only);
  // bounds 10x.
  EXPECT_LT((p - *gt.Position(t_end)).norm(), 1e-4);
  EXPECT_LT(so3::Minus(q, *gt.Rotation(t_end)).norm(), 5e-7);
  // Noise-free means exactly zero bias.
  EXPECT_EQ(rec.imu.back().gyro_bias, Eigen::Vector3d::Zero());
}

TEST(Imu, NoisySamplesHaveTheConfiguredWhiteNoise) {
  Simulator sim = MakeSim("lvi", ScenePreset::kCampus, MotionKind::kVehicle, 4.0, true);
  Recorder rec;
  sim.Run(&rec);
  const auto& gt = sim.GroundTruth();
  double sum = 0.0;
  int n = 0;
  for (const ImuSample& s : rec.imu) {
    if (s.t_ns > 1900000000) break;  // standing still: w = 0
    sum += (s.gyro - s.gyro_bias - *gt.AngularVelocity(s.t_ns)).squaredNorm();
    n += 3;
  }
  const double sigma = std::sqrt(sum / n);
  const double expected = sim.Layout().imu.gyro_noise * std::sqrt(sim.Layout().imu.rate_hz);
  EXPECT_NEAR(sigma, expected, 0.05 * expected);
  EXPECT_GT(sim.InitialGyroBias().norm(), 0.0);
}

TEST(Lidar, NoiseFreePointsMappedAtTheirOwnTimeLieOnTheSurfaces) {
  for (const char* layout : {"viral", "lvi", "ncd"}) {
    Simulator sim = MakeSim(layout, ScenePreset::kHall, MotionKind::kHandheld, 5.0, false);
    Recorder rec;
    sim.Run(&rec);
    ASSERT_FALSE(rec.scans.empty());
    const LidarScan& scan = rec.scans.back();  // moving and shaking by now
    const LidarSpec& spec = sim.Layout().lidars[scan.lidar];
    int valid = 0;
    double worst = 0.0;
    for (const LidarPoint& pt : scan.points) {
      if (!pt.valid) continue;
      ++valid;
      const spline::Pose pose = *sim.GroundTruth().PoseAt(pt.t_ns);
      const Eigen::Vector3d p_w = pose.p_w_b + pose.q_w_b * (spec.T_imu_lidar * pt.p.cast<double>());
      worst = std::max(worst, sim.GetScene().DistanceToSurface(p_w));
      ASSERT_GE(pt.t_ns, scan.start_ns);
      ASSERT_LT(pt.t_ns, scan.end_ns);
    }
    EXPECT_GT(valid, 0.5 * GeometryOf(spec.model).lasers * GeometryOf(spec.model).columns) << layout;
    RecordProperty(std::string("worst_distance_m_") + layout, ::testing::PrintToString(worst));
    // Measured: 1.0e-6 m (points are stored as float); bound 1e-5 m.
    EXPECT_LT(worst, 1e-5) << layout;
    // With the pose at the scan start instead, the shaking shows: points leave the surfaces.
    const spline::Pose start = *sim.GroundTruth().PoseAt(scan.start_ns);
    double skewed = 0.0;
    for (const LidarPoint& pt : scan.points) {
      if (!pt.valid) continue;
      const Eigen::Vector3d p_w = start.p_w_b + start.q_w_b * (spec.T_imu_lidar * pt.p.cast<double>());
      skewed = std::max(skewed, sim.GetScene().DistanceToSurface(p_w));
    }
    EXPECT_GT(skewed, 0.05) << layout;
  }
}

TEST(Lidar, MiscalibratedBeamsReportPointsOffTheSurfaces) {
  // Each laser fires off its nominal elevation, its points reported along the nominal one: mapped
  // with the exact pose, they leave the surfaces by about range x the elevation error.
  SimulatorOptions o;
  o.layout = "lvi";
  o.scene = ScenePreset::kHall;
  o.motion.kind = MotionKind::kHandheld;
  o.motion.duration_s = 3.0;
  o.noise = false;
  o.camera = false;
  o.seed = 5;
  o.lidar_beam_error_deg = 0.3;
  Simulator sim;
  std::string error;
  ASSERT_TRUE(sim.Init(o, &error)) << error;
  const LidarSpec& spec = sim.Layout().lidars.front();
  ASSERT_EQ(spec.elevation_error.size(), 16u);
  double sq = 0.0;
  for (double e : spec.elevation_error) sq += e * e;
  const double rms_deg = std::sqrt(sq / 16.0) * 180.0 / M_PI;
  EXPECT_GT(rms_deg, 0.1);  // 16 draws of N(0, 0.3 deg)
  EXPECT_LT(rms_deg, 0.6);
  Recorder rec;
  sim.Run(&rec);
  ASSERT_FALSE(rec.scans.empty());
  const LidarScan& scan = rec.scans.back();
  double sum = 0.0;
  int n = 0;
  for (const LidarPoint& pt : scan.points) {
    if (!pt.valid) continue;
    const spline::Pose pose = *sim.GroundTruth().PoseAt(pt.t_ns);
    const Eigen::Vector3d p_w = pose.p_w_b + pose.q_w_b * (spec.T_imu_lidar * pt.p.cast<double>());
    sum += sim.GetScene().DistanceToSurface(p_w);
    ++n;
  }
  ASSERT_GT(n, 0);
  RecordProperty("mean_distance_m", ::testing::PrintToString(sum / n));
  // Measured: 0.012 m mean (exact beams: 1e-6 m, the test above); bound 1 mm.
  EXPECT_GT(sum / n, 1e-3);
}

TEST(Lidar, OrganizedOusterScansZeroTheMissingReturnsAndKeepColumnTimes) {
  Simulator sim = MakeSim("ncd", ScenePreset::kOpenField, MotionKind::kHandheld, 3.0, true);
  Recorder rec;
  sim.Run(&rec);
  const LidarScan& scan = rec.scans.front();
  ASSERT_EQ(scan.height, 64);
  ASSERT_EQ(scan.width, 1024);
  int missing = 0;
  for (int r = 0; r < scan.height; ++r) {
    for (int c = 0; c < scan.width; ++c) {
      const LidarPoint& pt = scan.points[r * scan.width + c];
      EXPECT_EQ(pt.ring, r);
      EXPECT_EQ(pt.t_ns, scan.start_ns + 100000000LL * c / 1024);
      if (!pt.valid) {
        ++missing;
        EXPECT_EQ(pt.p, Eigen::Vector3f::Zero());
        EXPECT_EQ(pt.range_mm, 0u);
      }
    }
  }
  EXPECT_GT(missing, 1000);  // the upper beams see the open sky
}

TEST(Camera, RenderedPixelsAgreeWithProjectedScenePoints) {
  Simulator sim = MakeSim("viral", ScenePreset::kHall, MotionKind::kDrone, 4.0, false, true);
  std::string error;
  const auto renderer = CameraRenderer::Create(sim.Layout().camera, &error);
  ASSERT_TRUE(renderer) << error;
  const int64_t t = 3000000000;
  const ImageFrame frame = renderer->Render(sim.GetScene(), sim.GroundTruth(), 0, t, 1, false, 2);
  const spline::Pose pose = *sim.GroundTruth().PoseAt(t);
  const Eigen::Isometry3d T_w_c = Eigen::Translation3d(pose.p_w_b) * pose.q_w_b * sim.Layout().camera.T_imu_cam;
  const auto& model = renderer->Model();
  std::mt19937 rng(74);
  int checked = 0;
  for (int i = 0; i < 400; ++i) {
    // A scene point seen through a random pixel...
    const Eigen::Vector2d uv(std::uniform_int_distribution<int>(5, model.Width() - 6)(rng),
                             std::uniform_int_distribution<int>(5, model.Height() - 6)(rng));
    Eigen::Vector3d bearing;
    ASSERT_TRUE(model.Lift(uv, &bearing));
    Ray ray;
    ray.origin = T_w_c.translation();
    ray.dir = T_w_c.linear() * bearing;
    SurfaceHit hit;
    if (!sim.GetScene().Intersect(ray, 1e-3, 1e4, &hit)) continue;
    const Eigen::Vector3d x_w = ray.origin + hit.t * ray.dir;
    // ... projects back to that pixel ...
    Eigen::Vector2d back;
    ASSERT_TRUE(model.Project(T_w_c.inverse() * x_w, &back));
    EXPECT_LT((back - uv).norm(), 1e-4);  // measured up to 3e-6 px (double round trip through the world)
    // ... and the rendered grey level is that point's shade.
    const double pixel_angle = renderer->PixelAngle(static_cast<int>(uv.x()), static_cast<int>(uv.y()));
    const double expected = CameraRenderer::Shade(sim.GetScene(), ray, pixel_angle, 1e4);
    EXPECT_NEAR(frame.pixels[static_cast<int>(uv.y()) * frame.width + static_cast<int>(uv.x())], expected, 0.51);
    ++checked;
  }
  EXPECT_GT(checked, 300);
}

TEST(Camera, ImagesHaveTextureForCornerDetection) {
  Simulator sim = MakeSim("lvi", ScenePreset::kOpenField, MotionKind::kHandheld, 4.0, true, true);
  std::string error;
  const auto renderer = CameraRenderer::Create(sim.Layout().camera, &error);
  const ImageFrame f = renderer->Render(sim.GetScene(), sim.GroundTruth(), 0, 3000000000, 1, true, 2);
  // Mean absolute horizontal gradient inside the fisheye circle: textured, not flat.
  double grad = 0.0;
  int n = 0, black = 0;
  for (int v = 0; v < f.height; ++v) {
    for (int u = 0; u + 1 < f.width; ++u) {
      const int a = f.pixels[v * f.width + u], b = f.pixels[v * f.width + u + 1];
      if (a == 0) ++black;
      if (a == 0 || b == 0) continue;
      grad += std::abs(a - b);
      ++n;
    }
  }
  EXPECT_GT(grad / n, 2.0);
  EXPECT_GT(black, 0.2 * f.width * f.height);  // outside the 320 px image circle
}

// ------------------------------------------------------------------------------- imperfections

/// Two runs of one sequence, without and with imperfections (noise as given).
struct Pair {
  Simulator ideal, real;
  Recorder a, b;
  Pair(const std::string& layout, ScenePreset scene, MotionKind motion, double duration, bool noise, bool camera,
       const Imperfections& im) {
    SimulatorOptions o = Options(layout, scene, motion, duration, noise, camera);
    std::string error;
    EXPECT_TRUE(ideal.Init(o, &error)) << error;
    o.imperfections = im;
    EXPECT_TRUE(real.Init(o, &error)) << error;
    ideal.Run(&a);
    real.Run(&b);
  }
};

TEST(Imperfections, RangeNoiseGrowsWithTheRange) {
  Imperfections im;
  im.lidar_range_noise_per_m = 0.002;
  const Pair p("ncd", ScenePreset::kCampus, MotionKind::kHandheld, 3.0, true, false, im);
  ASSERT_EQ(p.a.scans.size(), p.b.scans.size());
  // The same draws: the difference of a return's ranges is 0.002 x range x its draw.
  double sq = 0.0;
  int n = 0;
  for (size_t s = 0; s < p.a.scans.size(); ++s) {
    for (size_t i = 0; i < p.a.scans[s].points.size(); ++i) {
      const LidarPoint &x = p.a.scans[s].points[i], &y = p.b.scans[s].points[i];
      if (!x.valid || !y.valid) continue;
      const double r = x.p.cast<double>().norm(), d = y.p.cast<double>().norm() - r;
      const double draw = d / (0.002 * r);
      sq += draw * draw;
      ++n;
    }
  }
  ASSERT_GT(n, 100000);
  // Each draw is the unit normal variable the base noise used: RMS 1.
  EXPECT_NEAR(std::sqrt(sq / n), 1.0, 0.05);
}

TEST(Imperfections, EachLaserHasItsOwnRangeOffset) {
  Imperfections im;
  im.lidar_beam_range_error = 0.02;
  const Pair p("viral", ScenePreset::kHall, MotionKind::kDrone, 3.0, false, false, im);
  const LidarScan &x = p.a.scans.back(), &y = p.b.scans.back();
  const LidarSpec& spec = p.real.Layout().lidars[x.lidar];
  ASSERT_EQ(spec.range_error.size(), 16u);
  double sq = 0.0;
  for (double e : spec.range_error) sq += e * e;
  EXPECT_GT(std::sqrt(sq / 16.0), 0.008);  // 16 draws of N(0, 2 cm)
  EXPECT_LT(std::sqrt(sq / 16.0), 0.04);
  int checked = 0;
  for (size_t i = 0; i < x.points.size(); ++i) {
    if (!x.points[i].valid || !y.points[i].valid) continue;
    const double d = y.points[i].p.cast<double>().norm() - x.points[i].p.cast<double>().norm();
    EXPECT_NEAR(d, spec.range_error[x.points[i].ring], 1e-4);
    ++checked;
  }
  EXPECT_GT(checked, 5000);
}

TEST(Imperfections, MixedPixelsLieBetweenTheSurfacesOfADepthEdge) {
  Imperfections im;
  im.lidar_mixed_pixels = 1.0;
  const Pair p("lvi", ScenePreset::kCampus, MotionKind::kVehicle, 3.0, false, false, im);
  const LidarSpec& spec = p.real.Layout().lidars.front();
  const LidarScan &x = p.a.scans.back(), &y = p.b.scans.back();  // VLP-16: the same returns, in order
  ASSERT_EQ(x.points.size(), y.points.size());
  int mixed = 0, off_surface = 0;
  for (size_t i = 0; i < x.points.size(); ++i) {
    const double d = y.points[i].p.cast<double>().norm() - x.points[i].p.cast<double>().norm();
    if (std::abs(d) < 1e-4) continue;
    ++mixed;
    const spline::Pose pose = *p.real.GroundTruth().PoseAt(y.points[i].t_ns);
    const Eigen::Vector3d p_w = pose.p_w_b + pose.q_w_b * (spec.T_imu_lidar * y.points[i].p.cast<double>());
    off_surface += p.real.GetScene().DistanceToSurface(p_w) > 0.01;
  }
  std::printf("%d of %zu returns mixed, %d of them off every surface\n", mixed, x.points.size(), off_surface);
  // Only at depth edges: a few percent of the returns (measured 1023 of 28580), most of them in
  // mid-air (873: a blend near either end of the edge lies within 1 cm of that surface).
  EXPECT_GT(mixed, 50);
  EXPECT_LT(mixed, static_cast<int>(x.points.size()) / 10);
  EXPECT_GT(off_surface, 0.7 * mixed);
}

/// Apparent frequency (Hz) of a zero-mean series sampled at rate_hz, from its zero crossings.
double CrossingFrequency(const std::vector<double>& x, double rate_hz) {
  int crossings = 0;
  for (size_t k = 1; k < x.size(); ++k) crossings += (x[k - 1] < 0.0) != (x[k] < 0.0);
  return 0.5 * crossings * rate_hz / static_cast<double>(x.size());
}

TEST(Imperfections, VibrationShakesTheImuInThePlatformsBand) {
  Imperfections im;
  im.imu_vibration = 1.0;
  for (const auto& [layout, motion, rms, lo, hi] :
       {std::tuple{"viral", MotionKind::kDrone, 1.0, 100.0, 192.5}, std::tuple{"lvi", MotionKind::kVehicle, 0.5, 20.0, 80.0}}) {
    SCOPED_TRACE(layout);
    const Pair p(layout, ScenePreset::kHall, motion, 4.0, false, false, im);
    ASSERT_EQ(p.a.imu.size(), p.b.imu.size());
    double sq_a = 0.0, sq_g = 0.0;
    std::vector<double> x;
    for (size_t k = 0; k < p.a.imu.size(); ++k) {
      sq_a += (p.b.imu[k].accel - p.a.imu[k].accel).squaredNorm();
      sq_g += (p.b.imu[k].gyro - p.a.imu[k].gyro).squaredNorm();
      x.push_back(p.b.imu[k].accel.x() - p.a.imu[k].accel.x());
    }
    const double n = 3.0 * p.a.imu.size(), rate = p.real.Layout().imu.rate_hz;
    // Per axis: RMS as asked (a drone's; the vehicle half of it), the gyro 0.02 rad/s per m/s^2.
    EXPECT_NEAR(std::sqrt(sq_a / n), rms, 0.15 * rms);
    EXPECT_NEAR(std::sqrt(sq_g / n), 0.02 * rms, 0.15 * 0.02 * rms);
    // A drone's 100-250 Hz at 385 Hz alias into 100-192.5 Hz; a vehicle's 20-80 Hz at 200 Hz do not.
    const double f = CrossingFrequency(x, rate);
    std::printf("%s: accelerometer vibration %.3f m/s^2 RMS, apparent %.0f Hz\n", layout, std::sqrt(sq_a / n), f);
    EXPECT_GT(f, lo);
    EXPECT_LT(f, hi);
  }
}

TEST(Imperfections, ScaleMisalignmentAndDriftAreWhatTheImuMeasures) {
  Imperfections im;
  im.imu_scale_error = 0.01;
  im.imu_misalignment = 0.005;
  im.imu_bias_drift = 0.05;
  const Pair p("ncd", ScenePreset::kHall, MotionKind::kHandheld, 6.0, false, false, im);
  const ImuErrors& e = p.real.DrawnImuErrors();
  EXPECT_GT((e.gyro_matrix - Eigen::Matrix3d::Identity()).norm(), 0.005);
  EXPECT_GT(e.accel_drift.norm(), 0.01);
  ASSERT_EQ(p.a.imu.size(), p.b.imu.size());
  for (size_t k = 0; k < p.a.imu.size(); k += 97) {
    const ImuSample &x = p.a.imu[k], &y = p.b.imu[k];  // the ideal one: exact, zero bias
    const double warm = 1.0 - std::exp(-NsToSec(x.t_ns) / e.drift_tau_s);
    EXPECT_LT((y.gyro - (e.gyro_matrix * x.gyro + warm * e.gyro_drift)).norm(), 1e-9);
    EXPECT_LT((y.accel - (e.accel_matrix * x.accel + warm * e.accel_drift)).norm(), 1e-9);
    EXPECT_LT((y.accel_bias - warm * e.accel_drift).norm(), 1e-12);  // the truth carries the drift
  }
}

TEST(Imperfections, ExposureSwingsAndBlurChangeTheImages) {
  Imperfections im;
  im.camera_exposure = 0.25;
  im.camera_blur_px = 2.0;
  const Pair p("viral", ScenePreset::kHall, MotionKind::kDrone, 8.0, false, true, im);
  ASSERT_EQ(p.a.images.size(), p.b.images.size());
  ASSERT_GT(p.a.images.size(), 60u);
  double lo = 10.0, hi = 0.0, grad_a = 0.0, grad_b = 0.0;
  for (size_t k = 0; k < p.a.images.size(); ++k) {
    const ImageFrame &x = p.a.images[k], &y = p.b.images[k];
    double sx = 0.0, sy = 0.0;
    for (size_t i = 0; i < x.pixels.size(); ++i) {
      sx += x.pixels[i];
      sy += y.pixels[i];
    }
    lo = std::min(lo, sy / sx);
    hi = std::max(hi, sy / sx);
    for (int v = 0; v < x.height; v += 4) {
      for (int u = 1; u < x.width; ++u) {
        const size_t i = static_cast<size_t>(v) * x.width + u;
        grad_a += std::abs(x.pixels[i] - x.pixels[i - 1]);
        grad_b += std::abs(y.pixels[i] - y.pixels[i - 1]) / std::max(0.1, sy / sx);  // at the same gain
      }
    }
  }
  std::printf("brightness ratio %.2f-%.2f over %zu frames, gradients %.0f %% of the sharp images'\n", lo, hi,
              p.a.images.size(), 100.0 * grad_b / grad_a);
  // +-25 % over 3-8 s periods, 8 s of frames: most of the swing is seen.
  EXPECT_LT(lo, 0.9);
  EXPECT_GT(hi, 1.1);
  EXPECT_GT(lo, 0.7);
  EXPECT_LT(hi, 1.3);
  EXPECT_LT(grad_b, 0.85 * grad_a);  // sigma up to 2 px per frame
}

TEST(Simulator, ClockOffsetsShiftOnlyThatSensorsStamps) {
  SimulatorOptions o;
  o.layout = "lvi";
  o.scene = ScenePreset::kOpenField;
  o.motion.kind = MotionKind::kVehicle;
  o.motion.duration_s = 3.0;
  o.camera = false;
  o.imu_time_offset = 0.015;
  o.dropouts = {{"lidar", 1.0, 1.0}};
  Simulator sim;
  std::string error;
  ASSERT_TRUE(sim.Init(o, &error)) << error;
  Recorder rec;
  sim.Run(&rec);
  for (size_t k = 0; k < rec.imu.size(); ++k) EXPECT_EQ(rec.imu_stamps[k] - rec.imu[k].t_ns, o.start_stamp_ns + 15000000);
  for (size_t k = 0; k < rec.scans.size(); ++k) {
    EXPECT_EQ(rec.scan_stamps[k], o.start_stamp_ns + rec.scans[k].start_ns);
    EXPECT_TRUE(rec.scans[k].start_ns < 1000000000 || rec.scans[k].start_ns >= 2000000000);  // the dropout
  }
  EXPECT_EQ(rec.scans.size(), 19u);  // 29 complete scans in 3 s minus 10 dropped
}

}  // namespace
}  // namespace clic::sim
