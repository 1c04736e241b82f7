// Online temporal calibration (paper Sec. V-C2): on a short simulated hand-held sequence whose IMU
// and camera clocks are offset from the LiDAR's by known amounts, CLIC recovers both offsets; once
// they settle the session starts again from the first message with them, and the trajectory of the
// first seconds (estimated with the wrong offsets) is replaced.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include "clic/common/config.h"
#include "clic/estimator/estimator.h"
#include "clic/estimator/options_io.h"
#include "clic/estimator/session.h"
#include "clic/sim/simulator.h"
#include "support/sim_feeder.h"
#include "support/sim_recording.h"
#include "support/tum_file.h"

namespace clic {
namespace {

struct Result {
  estimator::Timing timing;
  int restarts = 0;
  bool restarted_before_finish = false;  ///< the second run caught up with the messages
  std::vector<spline::TimedPose> poses;  ///< trajectory.tum as written
  std::vector<int64_t> offset_times;     ///< time_offsets.csv's window ends
  std::string timing_json;
  double ape = 0.0;
  test::UpdateCounts updates;  ///< Session::Process() said
};

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// The Newer College layout (campus, hand-held, camera) with the IMU's stamps imu_offset and the
/// camera's camera_offset off the true time, simulated once for the runs on it.
using Sequence = test::RecordedSequence;

std::unique_ptr<Sequence> Simulate(double duration_s, double imu_offset, double camera_offset) {
  sim::SimulatorOptions o;
  o.layout = "ncd";
  o.scene = sim::ScenePreset::kCampus;
  o.motion.kind = sim::MotionKind::kHandheld;
  o.motion.duration_s = duration_s;
  o.seed = 2;
  o.imu_time_offset = imu_offset;
  o.camera_time_offset = camera_offset;
  return test::Record(o);
}

/// A CLIC session on the sequence.
Result RunClic(const Sequence& seq, const std::vector<std::string>& overrides, const std::string& name,
               double rerun_slice_s = 0.0) {
  const sim::SimulatorOptions& o = seq.options;
  Config cfg = Config::FromFile(std::string(CLIC_SOURCE_DIR) + "/config/ncd/clic.yaml");
  cfg.ApplyOverrides(overrides);
  estimator::SessionOptions so;
  so.rerun_slice_s = rerun_slice_s;
  so.out_dir = (std::filesystem::temp_directory_path() / ("clic_time_offsets_" + name + "_" + std::to_string(::getpid())))
                   .string();
  Result r;
  {
    estimator::Session session(estimator::LoadEstimatorOptions(cfg), so, cfg.EffectiveYaml(),
                               Logger(nullptr, LogLevel::kWarn));
    test::Feeder feeder(&session, o.start_stamp_ns);
    feeder.images = true;
    seq.recorded.Replay(&feeder);
    r.restarted_before_finish = session.Restarts() > 0;
    r.updates = feeder.updates;
    session.Finish(1.0);
    r.timing = session.Core().Timings();
    r.restarts = session.Restarts();
  }
  r.poses = test::ReadTum(so.out_dir + "/trajectory.tum").poses;
  std::ifstream csv(so.out_dir + "/time_offsets.csv");
  std::string line;
  while (std::getline(csv, line)) {
    if (!line.empty() && line[0] != '#') r.offset_times.push_back(test::StampNs(line.substr(0, line.find(','))));
  }
  r.timing_json = Slurp(so.out_dir + "/timing.json");
  std::filesystem::remove_all(so.out_dir);
  r.ape = r.poses.empty() ? 1e9 : test::Ape(r.poses, seq.sim.GroundTruth(), o.start_stamp_ns);
  return r;
}

bool StrictlyIncreasing(const std::vector<int64_t>& t) {
  for (size_t i = 1; i < t.size(); ++i) {
    if (t[i] <= t[i - 1]) return false;
  }
  return true;
}

TEST(TimeOffsetCalibration, RecoversKnownImuAndCameraOffsetsAndStartsAgainWithThem) {
  // Stamps = true time + offset, so the offsets to find are their negatives: t_I = +15 ms (an IMU
  // sample stamped t was measured at t + t_I), t_C = -12 ms.
  const double imu_offset = -0.015, camera_offset = 0.012;
  const double duration_s = 14.0;
  const auto seq = Simulate(duration_s, imu_offset, camera_offset);
  const Result once = RunClic(*seq, {"estimator.opt_time_offset=true", "estimator.time_offset_rerun=false"}, "once");
  // The second run catches up in slices of 5 ms per message, as in the live node (offline it
  // catches up at once; the same code with no limit).
  const Result rerun = RunClic(*seq, {"estimator.opt_time_offset=true"}, "rerun", 0.005);
  for (const Result* r : {&once, &rerun}) {
    ASSERT_FALSE(r->timing.time_offsets.empty());
    const auto& first = r->timing.time_offsets.front();
    EXPECT_FALSE(first.estimated);  // held at the start values for time_offset_delay_s
    const auto& last = r->timing.time_offsets.back();
    ASSERT_TRUE(last.estimated);
    std::printf("%s: t_I %.3f ms (truth %.1f), t_C %.3f ms (truth %.1f), APE %.4f m, %zu poses\n",
                r == &once ? "without restart" : "restarted", last.imu * 1e3, -imu_offset * 1e3, last.camera * 1e3,
                -camera_offset * 1e3, r->ape, r->poses.size());
    // Measured: without the restart t_I 15.112 ms, t_C -12.096 ms at the end (errors 0.11 and
    // 0.10 ms); with it 15.018 and -12.220 ms; the bounds allow 1 ms. (scripts/bench_time_offsets runs the sweep of the
    // paper's Fig. 11 over 60 s.)
    EXPECT_NEAR(last.imu, -imu_offset, 1e-3);
    EXPECT_NEAR(last.camera, -camera_offset, 1e-3);
    std::vector<int64_t> t;
    for (const auto& p : r->poses) t.push_back(p.t_ns);
    EXPECT_TRUE(StrictlyIncreasing(t)) << "trajectory.tum";
    EXPECT_TRUE(StrictlyIncreasing(r->offset_times)) << "time_offsets.csv";
  }
  EXPECT_EQ(once.restarts, 0);
  EXPECT_EQ(once.timing_json.find("time_offset_restart"), std::string::npos);
  // The restart happened once, timing.json says when, and trajectory.tum was written anew: the
  // same span of poses as without it, not the first seconds twice.
  EXPECT_EQ(rerun.restarts, 1);
  EXPECT_TRUE(rerun.restarted_before_finish);
  // Session::Process() said so: the offsets settled once in each, and the second run replaced the first once.
  EXPECT_EQ(once.updates.offsets_settled, 1);
  EXPECT_EQ(once.updates.restarted, 0);
  EXPECT_EQ(rerun.updates.offsets_settled, 1);
  EXPECT_EQ(rerun.updates.restarted, 1);
  EXPECT_EQ(rerun.updates.reset + once.updates.reset, 0);
  EXPECT_NE(rerun.timing_json.find("\"time_offset_restart\": {\"data_s\": "), std::string::npos);
  // Over the data they settled on, the second run holds the offsets and estimates them after it
  // (estimated again from the start, they take the first motion's pull once more: on an NCD
  // hand-held hall walk with t_I = -15 ms, 2.5 ms off and an APE of 2.4 mm against 1.2 mm given).
  const std::string key = "\"time_offset_restart\": {\"data_s\": ";
  const size_t at = rerun.timing_json.find(key);
  ASSERT_NE(at, std::string::npos);
  const double restart_data_s = std::stod(rerun.timing_json.substr(at + key.size()));
  const auto& rows = rerun.timing.time_offsets;
  ASSERT_FALSE(rows.empty());
  int held = 0, estimated_after = 0;
  for (const auto& row : rows) {
    const double t = NsToSec(row.t_ns - rows.front().t_ns);
    if (t < restart_data_s - 1.0) {
      ++held;
      EXPECT_FALSE(row.estimated) << "at " << t << " s";
      EXPECT_EQ(row.imu, rows.front().imu) << "at " << t << " s";
      EXPECT_EQ(row.camera, rows.front().camera) << "at " << t << " s";
    } else if (row.estimated) {
      ++estimated_after;
    }
  }
  std::printf("the second run held the offsets over %d windows (%.2f s of data), then estimated them in %d\n", held,
              restart_data_s, estimated_after);
  EXPECT_GT(held, 20);
  EXPECT_GT(estimated_after, 20);
  ASSERT_FALSE(once.poses.empty());
  ASSERT_FALSE(rerun.poses.empty());
  EXPECT_EQ(rerun.poses.front().t_ns, once.poses.front().t_ns);
  EXPECT_NEAR(static_cast<double>(rerun.poses.size()), static_cast<double>(once.poses.size()), 2.0);
  // Its first seconds no longer carry the offsets' error. Measured: APE 0.0031 m without the
  // restart, 0.0019 m with it (t_I 15.018, t_C -12.220 ms at the end). (Before the offsets were
  // estimated from the first motion on, 5 s after the initialization: 0.0149 against 0.0019 m.)
  EXPECT_LT(rerun.ape, 0.8 * once.ape);
  EXPECT_LT(once.ape, 0.05);
}

TEST(TimeOffsetCalibration, StandingStillTheOffsetsAreHeldAndTheyAreEstimatedFromTheFirstMotionOn) {
  // 6 s standing still, then a hand-held walk; the IMU 10 ms late (t_I = +10 ms), CLIO.
  sim::SimulatorOptions o;
  o.layout = "ncd";
  o.scene = sim::ScenePreset::kHall;
  o.motion.kind = sim::MotionKind::kHandheld;
  o.motion.duration_s = 12.0;
  o.motion.still_s = 6.0;
  o.seed = 3;
  o.camera = false;
  o.imu_time_offset = -0.010;
  sim::Simulator sim;
  std::string error;
  ASSERT_TRUE(sim.Init(o, &error)) << error;
  Config cfg = Config::FromFile(std::string(CLIC_SOURCE_DIR) + "/config/ncd/clio.yaml");
  cfg.ApplyOverrides({"estimator.opt_time_offset=true", "estimator.time_offset_delay_s=0"});
  estimator::Estimator est(estimator::LoadEstimatorOptions(cfg), Logger(nullptr, LogLevel::kWarn));
  test::Feeder feeder(&est, o.start_stamp_ns);
  sim.Run(&feeder);
  const auto& rows = est.Timings().time_offsets;
  ASSERT_FALSE(rows.empty());
  int still = 0, estimated = 0;
  for (const auto& row : rows) {
    const double t = NsToSec(row.t_ns - o.start_stamp_ns);
    if (t < o.motion.still_s) {  // not observable: held at the start value, even with no delay
      ++still;
      EXPECT_FALSE(row.estimated) << "at " << t << " s";
      EXPECT_EQ(row.imu, 0.0) << "at " << t << " s";
    }
    estimated += row.estimated;
  }
  EXPECT_GT(still, 30);
  EXPECT_GT(estimated, 30);
  // Measured: 10.07 ms at the end (before the offsets were held standing still, with no delay
  // they wandered by up to 39 ms in the still seconds of such a sequence).
  std::printf("still 6 s, then walking: t_I %.3f ms (truth 10), %d of %zu windows estimated it\n", rows.back().imu * 1e3,
              estimated, rows.size());
  EXPECT_NEAR(rows.back().imu, 0.010, 1e-3);
}

}  // namespace
}  // namespace clic
