// Robustness (issue 10) on short simulated sequences: messages out of order, duplicated or from a
// clock far off; an IMU gap; time going back (a looping bag); a LiDAR or the camera silent for a
// while, the second LiDAR of CLIO2 missing; divergence. In each case the estimator keeps going (or
// starts over) without publishing nonsense, and says once what was wrong and what it did.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <limits>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <chrono>
#include <optional>
#include <variant>
#include <vector>

#include "clic/common/config.h"
#include "clic/estimator/estimator.h"
#include "clic/estimator/options_io.h"
#include "clic/estimator/session.h"
#include "clic/sim/simulator.h"
#include "support/sim_feeder.h"
#include "support/tum_file.h"

namespace clic {
namespace {

using Message = std::variant<ImuSample, LidarScan, Image>;

/// Keeps every log line (both threads may write).
class Lines : public LogSink {
 public:
  void Write(LogLevel level, std::string_view message) override {
    std::lock_guard<std::mutex> lock(mu_);
    lines_.push_back({level, std::string(message)});
  }
  /// Lines at or above `level` that contain `word`.
  int Count(const std::string& word, LogLevel level = LogLevel::kInfo) const {
    std::lock_guard<std::mutex> lock(mu_);
    int n = 0;
    for (const auto& [l, text] : lines_) n += l >= level && text.find(word) != std::string::npos ? 1 : 0;
    return n;
  }
  std::string All() const {
    std::lock_guard<std::mutex> lock(mu_);
    std::string out;
    for (const auto& [l, text] : lines_) out += std::string(LogLevelName(l)) + ": " + text + "\n";
    return out;
  }

 private:
  mutable std::mutex mu_;
  std::vector<std::pair<LogLevel, std::string>> lines_;
};

/// Feeds the simulator's messages through a fault: a function that turns each message into the
/// messages delivered instead (none: dropped; two: duplicated; it may hold one back to reorder).
class FaultFeeder : public sim::SimSink {
 public:
  using Fault = std::function<void(Message m, std::vector<Message>* out)>;
  FaultFeeder(estimator::Estimator* est, int64_t base) : est_(est), base_(base) {}
  FaultFeeder(estimator::Session* session, int64_t base) : session_(session), base_(base) {}
  void Imu(const sim::ImuSample& s, int64_t stamp_ns, int64_t) override { Emit(ImuSample{stamp_ns, s.gyro, s.accel}); }
  void Lidar(const sim::LidarScan& scan, int64_t, int64_t) override { Emit(test::ToLidarScan(scan, base_)); }
  void Image(const sim::ImageFrame& f, int64_t stamp_ns, int64_t) override {
    if (images) Emit(clic::Image{stamp_ns, f.width, f.height, f.pixels, {}});
  }
  void Prism(const Eigen::Vector3d&, int64_t, int64_t) override {}
  void Emit(Message m) {
    std::vector<Message> out;
    if (fault) fault(std::move(m), &out);
    else out.push_back(std::move(m));
    for (const Message& x : out) Feed(x);
  }
  void Feed(const Message& m) {
    if (const auto* s = std::get_if<ImuSample>(&m)) {
      session_ ? session_->AddImu(*s) : est_->AddImu(*s);
    } else if (const auto* scan = std::get_if<LidarScan>(&m)) {
      session_ ? session_->AddScan(*scan) : est_->AddScan(*scan);
    } else {
      session_ ? session_->AddImage(std::get<clic::Image>(m)) : est_->AddImage(std::get<clic::Image>(m));
    }
    if (session_) {
      updates.Add(session_->Process());
    } else if (est_->Process() > 0) {
      for (const auto& p : est_->TakeFinalPoses()) poses.push_back(p);
    }
  }
  Fault fault;
  bool images = false;
  std::vector<spline::TimedPose> poses;
  test::UpdateCounts updates;  ///< with a session

 private:
  estimator::Estimator* est_ = nullptr;
  estimator::Session* session_ = nullptr;
  int64_t base_;
};

/// A short sequence: the viral hall drone (one Ouster) by default, 12 s, seed 5.
sim::SimulatorOptions Sequence(double duration_s = 12.0) {
  sim::SimulatorOptions o;
  o.layout = "viral";
  o.scene = sim::ScenePreset::kHall;
  o.motion.kind = sim::MotionKind::kDrone;
  o.motion.duration_s = duration_s;
  o.camera = false;
  o.num_lidars = 1;
  o.seed = 5;
  return o;
}

sim::SimulatorOptions CampusWithCamera(double duration_s) {
  sim::SimulatorOptions o;
  o.layout = "lvi";
  o.scene = sim::ScenePreset::kCampus;
  o.motion.kind = sim::MotionKind::kVehicle;
  o.motion.duration_s = duration_s;
  o.camera = true;
  o.seed = 5;
  return o;
}

estimator::EstimatorOptions Options(const std::string& config) {
  return estimator::LoadEstimatorOptions(Config::FromFile(std::string(CLIC_SOURCE_DIR) + "/config/" + config));
}

struct Result {
  std::vector<spline::TimedPose> poses;
  double ape = std::numeric_limits<double>::infinity();
  int64_t dropped_imu = 0;
  estimator::Timing timing;
  std::optional<estimator::Estimator::Divergence> diverged;
};

/// Runs the estimator on a sequence through a fault.
Result RunFaulty(const std::string& config, const sim::SimulatorOptions& o, FaultFeeder::Fault fault, Lines* lines,
           bool images = false) {
  sim::Simulator sim;
  std::string error;
  EXPECT_TRUE(sim.Init(o, &error)) << error;
  estimator::Estimator est(Options(config), Logger(std::shared_ptr<LogSink>(lines, [](LogSink*) {}), LogLevel::kInfo));
  FaultFeeder feeder(&est, o.start_stamp_ns);
  feeder.fault = std::move(fault);
  feeder.images = images;
  sim.Run(&feeder);
  for (const auto& p : est.TakeRemainingPoses()) feeder.poses.push_back(p);
  Result r;
  r.poses = feeder.poses;
  if (!r.poses.empty()) r.ape = test::Ape(r.poses, sim.GroundTruth(), o.start_stamp_ns);
  r.dropped_imu = est.DroppedImu();
  r.timing = est.Timings();
  r.diverged = est.Diverged();
  return r;
}

/// The largest speed between consecutive poses (m/s): what a published trajectory that went wrong shows.
double MaxStepSpeed(const std::vector<spline::TimedPose>& poses) {
  double v = 0.0;
  for (size_t i = 1; i < poses.size(); ++i) {
    const double dt = NsToSec(poses[i].t_ns - poses[i - 1].t_ns);
    if (dt > 0.0) v = std::max(v, (poses[i].p_w_b - poses[i - 1].p_w_b).norm() / dt);
  }
  return v;
}

/// The position error at the last pose after aligning the whole run (m).
double EndError(const std::vector<spline::TimedPose>& est, const spline::CubicTrajectory& truth, int64_t base) {
  Eigen::Matrix3Xd a(3, est.size()), b(3, est.size());
  for (size_t i = 0; i < est.size(); ++i) {
    a.col(i) = est[i].p_w_b;
    b.col(i) = truth.PoseAt(est[i].t_ns - base)->p_w_b;
  }
  const Eigen::Matrix4d T = Eigen::umeyama(a, b, false);
  return (T.topLeftCorner<3, 3>() * a.col(a.cols() - 1) + T.topRightCorner<3, 1>() - b.col(b.cols() - 1)).norm();
}

// ---------------------------------------------------------------------------------------------
// Messages (the ROS conversions' own refusals are in test_pointcloud_conversion, test_image_conversion)

TEST(Robustness, ImagesOfAnotherSizeOrThatDoNotDecodeAreDroppedWithOneErrorEach) {
  for (const bool thread : {false, true}) {
    Lines log;
    estimator::EstimatorOptions o = Options("lvi/clic.yaml");
    o.camera->frontend_thread = thread;
    estimator::Estimator est(o, Logger(std::shared_ptr<LogSink>(&log, [](LogSink*) {})));
    int64_t t = 1000000000000LL;
    for (int k = 0; k < 10; ++k, t += 50000000) {
      est.AddImu({t, Eigen::Vector3d::Zero(), Eigen::Vector3d(0.0, 0.0, 9.81)});
      clic::Image small{t, 320, 240, std::vector<uint8_t>(320 * 240, 128), {}};
      est.AddImage(small);
      est.AddImu({t + 20000000, Eigen::Vector3d::Zero(), Eigen::Vector3d(0.0, 0.0, 9.81)});
      clic::Image garbage{t + 25000000, 0, 0, {}, std::vector<uint8_t>(100, 0xab)};  // not a JPEG or PNG
      est.AddImage(garbage);
      est.Process();
    }
    // The front-end thread's refusals are reported when its results are taken.
    for (int k = 0; k < 200 && log.Count("cannot be decoded") == 0; ++k) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      est.Process();
    }
    EXPECT_EQ(log.Count("images of another size are dropped", LogLevel::kError), 1) << log.All();
    EXPECT_EQ(log.Count("cannot be decoded: such images are dropped", LogLevel::kError), 1) << log.All();
    EXPECT_EQ(est.Timings().images, 0);
  }
}

// ---------------------------------------------------------------------------------------------
// Time

TEST(Robustness, OutOfOrderAndDuplicatedMessagesAreDroppedAndReportedOnce) {
  Lines clean_log, log;
  const Result clean = RunFaulty("viral/clio.yaml", Sequence(), nullptr, &clean_log);
  // Every 50th IMU sample twice, every 97th pair swapped, every 7th scan twice, and once a scan
  // held back behind the next one (it then arrives older than the newest: dropped).
  int imu = 0, scans = 0, expected_drops = 0;
  std::optional<Message> held;
  const Result r = RunFaulty("viral/clio.yaml", Sequence(), [&](Message m, std::vector<Message>* out) {
    if (std::holds_alternative<ImuSample>(m)) {
      ++imu;
      if (held && std::holds_alternative<ImuSample>(*held)) {
        out->push_back(m);
        out->push_back(*held);  // older than m: dropped
        ++expected_drops;
        held.reset();
        return;
      }
      if (imu % 97 == 0) return void(held = m);
      out->push_back(m);
      if (imu % 50 == 0) {
        out->push_back(m);
        ++expected_drops;
      }
      return;
    }
    if (std::holds_alternative<LidarScan>(m)) {
      ++scans;
      if (scans == 40) return void(held = m);
      out->push_back(m);
      if (held && std::holds_alternative<LidarScan>(*held)) {
        out->push_back(*held);
        held.reset();
      }
      if (scans % 7 == 0) out->push_back(m);
    }
  }, &log);
  RecordProperty("ape_clean_m", ::testing::PrintToString(clean.ape));
  RecordProperty("ape_m", ::testing::PrintToString(r.ape));
  // The duplicates and the late one of each swapped pair are dropped.
  EXPECT_GT(expected_drops, 100);
  EXPECT_EQ(r.dropped_imu, expected_drops) << log.All();
  EXPECT_EQ(log.Count("not newer than the previous one", LogLevel::kWarn), 2) << log.All();  // IMU, LiDAR: once each
  // Measured: clean 2.09 mm, faulty 2.10 mm (seed 5, 12 s).
  EXPECT_LT(r.ape, 1.5 * clean.ape);
  EXPECT_FALSE(r.diverged) << log.All();
  EXPECT_GT(r.poses.size(), clean.poses.size() - 5);
}

TEST(Robustness, AHalfSecondImuGapIsReportedAndBridged) {
  for (const double gap_s : {0.5, 0.3}) {
    Lines log;
    sim::SimulatorOptions o = Sequence();
    o.dropouts.push_back({"imu", 6.0, gap_s});
    const Result r = RunFaulty("viral/clio.yaml", o, nullptr, &log);
    RecordProperty("ape_gap_" + std::to_string(gap_s) + "_m", ::testing::PrintToString(r.ape));
    EXPECT_EQ(log.Count("IMU: no sample for", LogLevel::kWarn), 1) << log.All();
    EXPECT_EQ(r.timing.imu_gaps, 1);
    EXPECT_FALSE(r.diverged) << log.All();
    // Measured: 2.4 mm for either gap (clean 2.1 mm); a 0.3 s gap had sent the estimate off before
    // the constant-velocity model across it.
    EXPECT_LT(r.ape, 0.005) << log.All();
    EXPECT_LT(MaxStepSpeed(r.poses), 4.0);  // the drone flies at ~1.5 m/s
  }
}

TEST(Robustness, ALidarClockSecondsOffIsDroppedWithOneError) {
  for (const double offset_s : {3.0, -3.0}) {
    Lines log;
    const Result r = RunFaulty("viral/clio.yaml", Sequence(6.0), [&](Message m, std::vector<Message>* out) {
      if (auto* scan = std::get_if<LidarScan>(&m)) {
        scan->start_ns += SecToNs(offset_s);
        scan->end_ns += SecToNs(offset_s);
        for (LidarPoint& p : scan->points) p.t_ns += SecToNs(offset_s);
      }
      out->push_back(std::move(m));
    }, &log);
    EXPECT_EQ(log.Count("s off the IMU's", LogLevel::kError), 1) << log.All();
    EXPECT_GT(r.timing.clock_skew_drops, 40);  // every scan of 6 s at 10 Hz but the first
    // No window without a usable scan: nothing is published from the IMU alone.
    EXPECT_EQ(r.poses.size(), 0u);
    EXPECT_EQ(r.timing.windows, 0);
  }
}

bool StrictlyIncreasing(const std::vector<spline::TimedPose>& poses) {
  for (size_t i = 1; i < poses.size(); ++i) {
    if (poses[i].t_ns <= poses[i - 1].t_ns) return false;
  }
  return true;
}

std::string TempDir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("clic_robustness_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  return dir.string();
}

TEST(Robustness, TimeGoingBackStartsANewSegmentFromAStaticInitialization) {
  // A looping bag: the same 9 s twice (the second pass stamped as the first).
  const sim::SimulatorOptions o = Sequence(9.0);
  sim::Simulator sim;
  std::string error;
  ASSERT_TRUE(sim.Init(o, &error)) << error;
  Lines log;
  const std::string out = TempDir("loop");
  estimator::SessionOptions so;
  so.out_dir = out;
  std::vector<Message> recorded;  // (the simulator runs once)
  FaultFeeder recorder(static_cast<estimator::Estimator*>(nullptr), o.start_stamp_ns);
  recorder.fault = [&](Message m, std::vector<Message>*) { recorded.push_back(std::move(m)); };
  sim.Run(&recorder);
  {
    estimator::Session session(Options("viral/clio.yaml"), so, "", Logger(std::shared_ptr<LogSink>(&log, [](LogSink*) {})));
    FaultFeeder feeder(&session, o.start_stamp_ns);
    for (int pass = 0; pass < 2; ++pass) {
      for (const Message& m : recorded) feeder.Feed(m);
    }
    session.Finish(1.0);
    ASSERT_EQ(session.Resets().size(), 1u) << log.All();
    EXPECT_EQ(session.Resets()[0].cause, "time-jump");
    EXPECT_FALSE(session.Resets()[0].seeded);
    EXPECT_EQ(session.Segment(), 2);
    // Session::Process() said so once (what the node starts a new path on).
    EXPECT_EQ(feeder.updates.reset, 1);
    EXPECT_EQ(feeder.updates.new_segment, 1);
    EXPECT_EQ(feeder.updates.restarted, 0);
    EXPECT_GT(feeder.updates.final_poses, 1400u);  // of the two passes' ~1,600 written
  }
  EXPECT_EQ(log.Count("went back in time", LogLevel::kWarn), 1) << log.All();
  const test::TumFile first = test::ReadTum(out + "/trajectory.tum"), second = test::ReadTum(out + "/trajectory_2.tum");
  ASSERT_GT(first.poses.size(), 700u);   // 100 Hz from the initialization at ~0.5 s
  ASSERT_GT(second.poses.size(), 700u);
  EXPECT_TRUE(StrictlyIncreasing(first.poses));
  EXPECT_TRUE(StrictlyIncreasing(second.poses));
  ASSERT_EQ(first.comments.size(), 2u);  // the header and the reset
  EXPECT_NE(first.comments[1].find("trajectory_2.tum"), std::string::npos) << first.comments[1];
  EXPECT_TRUE(std::filesystem::exists(out + "/map.pcd"));
  EXPECT_TRUE(std::filesystem::exists(out + "/map_2.pcd"));
  const double ape1 = test::Ape(first.poses, sim.GroundTruth(), o.start_stamp_ns);
  const double ape2 = test::Ape(second.poses, sim.GroundTruth(), o.start_stamp_ns);
  RecordProperty("ape_first_m", ::testing::PrintToString(ape1));
  RecordProperty("ape_second_m", ::testing::PrintToString(ape2));
  // Measured: 1.05 / 1.05 mm; the second pass exactly as the first.
  EXPECT_LT(ape1, 0.004);
  EXPECT_LT(ape2, 0.004);
  std::ifstream timing(out + "/timing.json");
  const std::string json((std::istreambuf_iterator<char>(timing)), std::istreambuf_iterator<char>());
  EXPECT_NE(json.find("\"cause\": \"time-jump\""), std::string::npos) << json;
  std::filesystem::remove_all(out);
}

// ---------------------------------------------------------------------------------------------
// Faults

TEST(Robustness, ALidarSilentForTwoSecondsIsBridgedByTheImuAndRealigned) {
  Lines log;
  sim::SimulatorOptions o = Sequence(14.0);
  o.dropouts.push_back({"lidar", 7.0, 2.0});
  sim::Simulator sim;
  std::string error;
  ASSERT_TRUE(sim.Init(o, &error)) << error;
  const Result r = RunFaulty("viral/clio.yaml", o, nullptr, &log);
  RecordProperty("ape_m", ::testing::PrintToString(r.ape));
  EXPECT_EQ(log.Count("LiDAR 0 silent after", LogLevel::kWarn), 1) << log.All();
  EXPECT_EQ(log.Count("LiDAR 0 delivers again"), 1) << log.All();
  EXPECT_GT(r.timing.lidar_silent_windows, 10);  // 2 s of 0.12 s windows, less the waiting
  EXPECT_FALSE(r.diverged) << log.All();
  const double end_error = EndError(r.poses, sim.GroundTruth(), o.start_stamp_ns);
  RecordProperty("end_error_m", ::testing::PrintToString(end_error));
  // Measured: 1.9 mm, END at the end (clean: 2.1 mm over 12 s).
  EXPECT_LT(r.ape, 0.006) << log.All();
  EXPECT_LT(end_error, 0.01);
  EXPECT_LT(MaxStepSpeed(r.poses), 4.0);
}

TEST(Robustness, TheSecondLidarOfClio2MissingEntirelyIsReportedAndClio2RunsOnOne) {
  Lines log;
  sim::SimulatorOptions o = Sequence();
  o.num_lidars = 2;
  const Result r = RunFaulty("viral/clio2.yaml", o, [&](Message m, std::vector<Message>* out) {
    if (const auto* scan = std::get_if<LidarScan>(&m); scan && scan->lidar == 1) return;
    out->push_back(std::move(m));
  }, &log);
  RecordProperty("ape_m", ::testing::PrintToString(r.ape));
  EXPECT_EQ(log.Count("LiDAR 1 has delivered nothing", LogLevel::kWarn), 1) << log.All();
  EXPECT_EQ(log.Count("LiDAR 0 silent"), 0) << log.All();
  EXPECT_FALSE(r.diverged) << log.All();
  EXPECT_GT(r.poses.size(), 1000u);
  // Measured: 2.1 mm.
  EXPECT_LT(r.ape, 0.006) << log.All();
}

TEST(Robustness, ClicKeepsGoingOnCameraAndImuWhileTheLidarIsSilentAndAsClioWithoutTheCamera) {
  for (const std::string sensor : {"lidar", "camera"}) {
    Lines log;
    sim::SimulatorOptions o = CampusWithCamera(10.0);
    o.dropouts.push_back({sensor, 5.0, 2.0});
    const Result r = RunFaulty("lvi/clic.yaml", o, nullptr, &log, true);
    RecordProperty("ape_" + sensor + "_m", ::testing::PrintToString(r.ape));
    EXPECT_EQ(log.Count(sensor == "lidar" ? "LiDAR 0 silent after" : "camera silent after", LogLevel::kWarn), 1)
        << log.All();
    EXPECT_EQ(log.Count(sensor == "lidar" ? "LiDAR 0 delivers again" : "camera delivers again"), 1) << log.All();
    EXPECT_FALSE(r.diverged) << log.All();
    EXPECT_GT(sensor == "lidar" ? r.timing.lidar_silent_windows : r.timing.camera_silent_windows, 10);
    EXPECT_GT(r.poses.size(), 850u);
    // Measured (10 s, seed 5): LiDAR silent 2 s 20 mm, camera silent 9.7 mm; see the README for
    // the same bags without the fault and with CLIO.
    EXPECT_LT(r.ape, sensor == "lidar" ? 0.04 : 0.02) << sensor << "\n" << log.All();
    EXPECT_LT(MaxStepSpeed(r.poses), 6.0);
  }
}

// ---------------------------------------------------------------------------------------------
// Divergence

/// Seeds an estimator with a state no platform has and feeds it a little of a sequence.
estimator::Estimator::Divergence SeededDivergence(const estimator::InitialState& seed) {
  const sim::SimulatorOptions o = Sequence(3.0);
  sim::Simulator sim;
  std::string error;
  EXPECT_TRUE(sim.Init(o, &error)) << error;
  Lines log;
  estimator::Estimator est(Options("viral/clio.yaml"), Logger(std::shared_ptr<LogSink>(&log, [](LogSink*) {})));
  est.Seed(seed);
  FaultFeeder feeder(&est, o.start_stamp_ns);
  sim.Run(&feeder);
  EXPECT_TRUE(est.Diverged().has_value()) << log.All();
  EXPECT_EQ(log.Count("diverged in the window", LogLevel::kWarn), 1) << log.All();
  EXPECT_TRUE(feeder.poses.empty());  // nothing of a diverged window
  return est.Diverged().value_or(estimator::Estimator::Divergence{});
}

TEST(Robustness, AStateBeyondPhysicalBoundsIsDivergence) {
  estimator::InitialState seed;
  seed.t_ns = Sequence().start_stamp_ns + SecToNs(0.5);
  seed.v_w = Eigen::Vector3d(80.0, 0.0, 0.0);
  EXPECT_EQ(SeededDivergence(seed).cause, "velocity");
  seed.v_w.setZero();
  seed.accel_bias = Eigen::Vector3d(0.0, 6.0, 0.0);
  EXPECT_EQ(SeededDivergence(seed).cause, "bias");
  seed.accel_bias.setZero();
  seed.p_w_i = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  const std::string cause = SeededDivergence(seed).cause;
  EXPECT_TRUE(cause == "nonfinite" || cause == "solver") << cause;
}

/// A CLIO session (viral) on a simulated sequence through a fault: its resets and trajectory.tum.
struct SessionResult {
  std::vector<estimator::Timing::Reset> resets;
  test::TumFile trajectory;
  std::optional<test::TumFile> trajectory_2;  ///< a second segment's, if there is one
  bool map_2 = false;                         ///< map_2.pcd written
};
SessionResult RunSession(sim::Simulator& sim, const sim::SimulatorOptions& o, FaultFeeder::Fault fault, Lines* log,
                         const std::string& name,
                         const estimator::EstimatorOptions& options = Options("viral/clio.yaml")) {
  const std::string out = TempDir(name);
  estimator::SessionOptions so;
  so.out_dir = out;
  SessionResult r;
  {
    estimator::Session session(options, so, "", Logger(std::shared_ptr<LogSink>(log, [](LogSink*) {})));
    FaultFeeder feeder(&session, o.start_stamp_ns);
    feeder.fault = std::move(fault);
    sim.Run(&feeder);
    session.Finish(1.0);
    r.resets = session.Resets();
  }
  r.trajectory = test::ReadTum(out + "/trajectory.tum");
  if (std::filesystem::exists(out + "/trajectory_2.tum")) r.trajectory_2 = test::ReadTum(out + "/trajectory_2.tum");
  r.map_2 = std::filesystem::exists(out + "/map_2.pcd");
  std::filesystem::remove_all(out);
  return r;
}

/// A fault: from shift_from on, the LiDAR sees a static world 40 m away (along no axis of the
/// hall), as if carried off: each point as seen from the true pose in the world moved.
FaultFeeder::Fault WorldMovedFrom(const sim::Simulator& sim, const sim::SimulatorOptions& o, int64_t shift_from) {
  const Eigen::Vector3d d(31.0, 23.0, 11.5);
  const Eigen::Matrix3d R_il = Options("viral/clio.yaml").lidars[0].T_imu_lidar.linear();
  return [&sim, &o, shift_from, d, R_il](Message m, std::vector<Message>* out) {
    if (auto* scan = std::get_if<LidarScan>(&m); scan && scan->start_ns >= shift_from) {
      for (LidarPoint& p : scan->points) {
        const Eigen::Matrix3d R_wl = sim.GroundTruth().PoseAt(p.t_ns - o.start_stamp_ns)->q_w_b * R_il;
        p.p += (R_wl.transpose() * d).cast<float>();
      }
    }
    out->push_back(std::move(m));
  };
}

std::vector<spline::TimedPose> PosesBefore(const std::vector<spline::TimedPose>& poses, int64_t t_ns) {
  std::vector<spline::TimedPose> before;
  for (const auto& p : poses) {
    if (p.t_ns < t_ns) before.push_back(p);
  }
  return before;
}

std::vector<spline::TimedPose> PosesAfter(const std::vector<spline::TimedPose>& poses, int64_t t_ns) {
  std::vector<spline::TimedPose> after;
  for (const auto& p : poses) {
    if (p.t_ns > t_ns) after.push_back(p);
  }
  return after;
}

TEST(Robustness, LostMapAlignmentIsDetectedAndTheRunReinitializedFromTheLastHealthyState) {
  // From 7 s on the LiDAR sees the world moved by 40 m (as if carried off): hardly a point
  // associates. The run must start over from its last healthy state and go on consistently.
  const sim::SimulatorOptions o = Sequence(14.0);
  sim::Simulator sim;
  std::string error;
  ASSERT_TRUE(sim.Init(o, &error)) << error;
  Lines log;
  const int64_t shift_from = o.start_stamp_ns + SecToNs(7.0);
  const SessionResult r = RunSession(sim, o, WorldMovedFrom(sim, o, shift_from), &log, "diverge");
  ASSERT_GE(r.resets.size(), 1u) << log.All();
  EXPECT_EQ(r.resets[0].cause, "association") << log.All();
  EXPECT_TRUE(r.resets[0].seeded);
  EXPECT_EQ(r.resets.size(), 1u) << log.All();
  EXPECT_EQ(log.Count("the map alignment is lost", LogLevel::kWarn), 2) << log.All();  // diverged, reset
  const test::TumFile& f = r.trajectory;
  ASSERT_EQ(f.comments.size(), 2u);
  EXPECT_NE(f.comments[1].find("reset at"), std::string::npos);
  EXPECT_TRUE(StrictlyIncreasing(f.poses));
  EXPECT_LT(MaxStepSpeed(f.poses), 4.0);  // nothing published from the diverged windows
  // The poses after the reset, on their own, follow the truth (a new map, the same motion).
  const std::vector<spline::TimedPose> after = PosesAfter(f.poses, shift_from + SecToNs(1.5));
  ASSERT_GT(after.size(), 300u);
  const double ape_after = test::Ape(after, sim.GroundTruth(), o.start_stamp_ns);
  RecordProperty("ape_after_reset_m", ::testing::PrintToString(ape_after));
  EXPECT_LT(ape_after, 0.01);  // measured 3.2 mm
}

TEST(Robustness, ASparseLidarThatAlwaysFindsFewPlanesIsNoLostAlignment) {
  // A VLP-16 standing, then walked, on an open field with structure from 45 m on: its standing
  // scans' rings find few planes (8.7 % of the points), and a new map from one scan the same.
  // That is the usual for this sensor here, not a lost alignment: before health.association_drop
  // bench_clic's 60 s sequence started over 9 times in its first 8.5 s (CLIO 0.0166 m).
  sim::SimulatorOptions o;
  o.layout = "lvi";
  o.scene = sim::ScenePreset::kOpenField;
  o.open_field_clearance = 45.0;
  o.motion.kind = sim::MotionKind::kHandheld;
  o.motion.duration_s = 12.0;
  o.camera = false;
  o.seed = 1;
  sim::Simulator sim;
  std::string error;
  ASSERT_TRUE(sim.Init(o, &error)) << error;
  Lines log;
  const SessionResult r = RunSession(sim, o, nullptr, &log, "sparse", Options("lvi/clio.yaml"));
  EXPECT_TRUE(r.resets.empty()) << log.All();  // before: 7 resets on these 12 s
  ASSERT_GT(r.trajectory.poses.size(), 1000u);
  const double ape = test::Ape(r.trajectory.poses, sim.GroundTruth(), o.start_stamp_ns);
  RecordProperty("ape_m", ::testing::PrintToString(ape));
  EXPECT_LT(ape, 0.01);  // measured 2.8 mm (before: 24.8 mm)
}

TEST(Robustness, AResetWithNoHealthyStateToSeedFromStartsANewSegment) {
  // The same loss of the map alignment, with health.seed_max_age_s = 0: the new estimator waits
  // for a static initialization, a new world frame, so its poses and map must not follow the old
  // frame's in trajectory.tum and map.pcd.
  const sim::SimulatorOptions o = Sequence(10.0);
  sim::Simulator sim;
  std::string error;
  ASSERT_TRUE(sim.Init(o, &error)) << error;
  Lines log;
  estimator::EstimatorOptions options = Options("viral/clio.yaml");
  options.health.seed_max_age_s = 0.0;
  const int64_t shift_from = o.start_stamp_ns + SecToNs(6.0);
  const SessionResult r = RunSession(sim, o, WorldMovedFrom(sim, o, shift_from), &log, "unseeded", options);
  ASSERT_EQ(r.resets.size(), 1u) << log.All();
  EXPECT_EQ(r.resets[0].cause, "association");
  EXPECT_FALSE(r.resets[0].seeded);
  const test::TumFile& f = r.trajectory;
  ASSERT_EQ(f.comments.size(), 2u);  // the header and the reset
  EXPECT_NE(f.comments[1].find("a static initialization, in a new world frame: trajectory_2.tum"), std::string::npos)
      << f.comments[1];
  ASSERT_FALSE(f.poses.empty());
  EXPECT_LE(f.poses.back().t_ns, r.resets[0].t_ns);  // nothing of the new frame in the old file
  EXPECT_LT(test::Ape(PosesBefore(f.poses, shift_from), sim.GroundTruth(), o.start_stamp_ns), 0.004);
  ASSERT_TRUE(r.trajectory_2.has_value()) << log.All();
  for (const auto& p : r.trajectory_2->poses) EXPECT_GT(p.t_ns, r.resets[0].t_ns);
  EXPECT_TRUE(r.map_2);
  // The drone flies on, so the new estimator waits for a static period: its windows of a steady
  // yaw are refused (init.max_gyro_mean), though a slower, smooth stretch may still pass for one.
  EXPECT_GE(log.Count("mean rate", LogLevel::kWarn), 1) << log.All();
  RecordProperty("poses_in_trajectory_2", static_cast<int>(r.trajectory_2->poses.size()));
}

TEST(Robustness, TheImuAloneForTooLongIsDivergenceAndTheRunGoesOnWhenTheLidarReturns) {
  Lines log;
  sim::SimulatorOptions o = Sequence(16.0);
  o.dropouts.push_back({"lidar", 6.0, 5.0});
  sim::Simulator sim;
  std::string error;
  ASSERT_TRUE(sim.Init(o, &error)) << error;
  const SessionResult r = RunSession(sim, o, nullptr, &log, "imu_only");
  ASSERT_EQ(r.resets.size(), 1u) << log.All();
  EXPECT_EQ(r.resets[0].cause, "imu-only");
  EXPECT_TRUE(r.resets[0].seeded);
  EXPECT_TRUE(StrictlyIncreasing(r.trajectory.poses));
  EXPECT_LT(MaxStepSpeed(r.trajectory.poses), 4.0);
  const std::vector<spline::TimedPose> after = PosesAfter(r.trajectory.poses, o.start_stamp_ns + SecToNs(12.0));
  ASSERT_GT(after.size(), 200u) << log.All();
  const double ape_after = test::Ape(after, sim.GroundTruth(), o.start_stamp_ns);
  RecordProperty("ape_after_return_m", ::testing::PrintToString(ape_after));
  EXPECT_LT(ape_after, 0.006);  // measured 1.5 mm
}

}  // namespace
}  // namespace clic
