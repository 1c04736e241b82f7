// The LiDAR's degeneracy (DegeneracyMonitor on lidar::PlaneInformation), in memory (simulator ->
// core): a straight tunnel and a corridor are reported along their axes from their first second;
// a campus drive, a drive through streets and a hall flight are not reported.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <tuple>
#include <vector>

#include "clic/common/config.h"
#include "clic/estimator/estimator.h"
#include "clic/estimator/options_io.h"
#include "clic/sim/simulator.h"
#include "support/sim_feeder.h"
#include "support/sim_recording.h"

namespace clic {
namespace {

struct Outcome {
  estimator::Timing timing;
  double end_drift = 0.0;  ///< m, the first pose aligned to the truth's
  double path = 0.0;       ///< m, the truth's from the first pose to the last
  int64_t first_pose_ns = 0;
  Eigen::Vector3d travel = Eigen::Vector3d::Zero();  ///< last estimated position - first
  /// The estimator's world frame in the simulator's, from the first poses.
  Eigen::Quaterniond q_align = Eigen::Quaterniond::Identity();
  double ape = 0.0;
};

using Sequence = test::RecordedSequence;

/// A simulated sequence (no camera), kept for the next run on the same one: most tests run the
/// estimator twice on each, with and without a feature, and a simulation costs 6-8 s.
const Sequence& Simulated(const std::string& layout, sim::ScenePreset scene, sim::MotionKind motion, double duration_s,
                          uint32_t seed) {
  static std::unique_ptr<Sequence> last;
  if (last && last->options.layout == layout && last->options.scene == scene && last->options.motion.kind == motion &&
      last->options.motion.duration_s == duration_s && last->options.seed == seed) {
    return *last;
  }
  sim::SimulatorOptions o;
  o.layout = layout;
  o.scene = scene;
  o.motion.kind = motion;
  o.motion.duration_s = duration_s;
  o.camera = false;
  o.seed = seed;
  last.reset();  // one sequence in memory at a time
  last = test::Record(o);
  return *last;
}

Outcome RunSequence(const std::string& config, const std::string& layout, sim::ScenePreset scene, sim::MotionKind motion,
                    double duration_s, uint32_t seed, const std::vector<std::string>& overrides = {}) {
  const Sequence& seq = Simulated(layout, scene, motion, duration_s, seed);
  const sim::SimulatorOptions& o = seq.options;
  const sim::Simulator& sim = seq.sim;
  Config cfg = Config::FromFile(std::string(CLIC_SOURCE_DIR) + "/config/" + config);
  cfg.ApplyOverrides(overrides);
  estimator::Estimator est(estimator::LoadEstimatorOptions(cfg), Logger(nullptr, LogLevel::kWarn));
  test::Feeder feeder(&est, o.start_stamp_ns);
  seq.recorded.Replay(&feeder);
  for (const auto& p : est.TakeRemainingPoses()) feeder.poses.push_back(p);
  Outcome r;
  r.timing = est.Timings();
  EXPECT_FALSE(feeder.poses.empty());
  if (!feeder.poses.empty()) {
    r.first_pose_ns = feeder.poses.front().t_ns;
    r.travel = feeder.poses.back().p_w_b - feeder.poses.front().p_w_b;
    const auto truth = [&](int64_t t_ns) { return sim.GroundTruth().PoseAt(t_ns - o.start_stamp_ns); };
    const auto g0 = truth(feeder.poses.front().t_ns), g1 = truth(feeder.poses.back().t_ns);
    if (g0 && g1) {
      const Eigen::Quaterniond q_align = g0->q_w_b * feeder.poses.front().q_w_b.conjugate();
      const Eigen::Vector3d t_align = g0->p_w_b - q_align * feeder.poses.front().p_w_b;
      r.end_drift = (q_align * feeder.poses.back().p_w_b + t_align - g1->p_w_b).norm();
      r.q_align = q_align;
    }
    for (int64_t t = feeder.poses.front().t_ns; t + SecToNs(0.1) <= feeder.poses.back().t_ns; t += SecToNs(0.1)) {
      const auto a = truth(t), b = truth(t + SecToNs(0.1));
      if (a && b) r.path += (b->p_w_b - a->p_w_b).norm();
    }
  }
  r.ape = test::Ape(feeder.poses, sim.GroundTruth(), o.start_stamp_ns);
  return r;
}

TEST(Degeneracy, ATunnelIsReportedAlongItsAxisFromItsFirstSecond) {
  const Outcome r = RunSequence("lvi/clio.yaml", "lvi", sim::ScenePreset::kTunnel, sim::MotionKind::kStraight, 12.0, 1);
  const estimator::Timing& t = r.timing;
  std::printf("tunnel 12 s: %lld of %lld windows degenerate in %zu spans, smallest ratio %.4f, APE %.3f m\n",
              static_cast<long long>(t.degenerate_windows), static_cast<long long>(t.windows), t.degenerate_spans.size(),
              t.min_translation_ratio, r.ape);
  ASSERT_FALSE(t.degenerate_spans.empty());
  const estimator::Timing::DegenerateSpan& first = t.degenerate_spans.front();
  // From the first second: the first window after the initialization (the first pose) already.
  EXPECT_LT(first.begin_ns - r.first_pose_ns, SecToNs(1.0));
  // Along the tunnel, in the estimator's world frame: the way the vehicle went (the straight
  // drive weaves by at most 1.5 degrees). Measured: 0.6 degrees off.
  const double cos_angle = std::abs(first.axis.dot(r.travel.normalized()));
  std::printf("the first span's axis %.1f degrees off the travel\n", std::acos(std::min(1.0, cos_angle)) * 180.0 / M_PI);
  EXPECT_GT(cos_angle, std::cos(5.0 * M_PI / 180.0));
  // Measured: 93 of 94 windows degenerate in one span (smallest ratio 0.0016; the bound 0.02).
  EXPECT_GT(t.degenerate_windows, 9 * t.windows / 10);
  EXPECT_LT(t.min_translation_ratio, 0.01);
}

TEST(Degeneracy, RemappingKeepsTheWallsFromPullingAlongTheTunnel) {
  // estimator.degenerate_remap: in the windows degenerate along one direction the walls' and the
  // floor's planes, fitted a little off parallel to the axis, no longer pull along it. Measured
  // here (in memory, 20 s, 84 m, end drift with the first pose aligned), off / on: seed 1 1.132 /
  // 0.136 m, seed 2 0.284 / 0.186 m, seed 3 2.224 / 0.795 m (sums 3.64 / 1.12 m) at 928b42e; earlier
  // 0.752 / 0.980, 0.198 / 0.160, 2.820 / 0.854 m; through the
  // simulator's bags (clic_offline): 1.196 / 0.220, 0.175 / 0.187, 2.241 / 1.208 m. One seed's
  // drift moves with any change to the first windows; the worst case is what the remapping cuts.
  // The thickness check (map.max_plane_thickness) is off here: it also rejects the planes of the
  // cabinets' faces, smeared along the axis, and with it the sums are 4.13 / 2.52 m (the tunnel's
  // figures with and without it: docs/results.md).
  double off_sum = 0.0, on_sum = 0.0;
  for (const uint32_t seed : {1u, 2u, 3u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const Outcome off = RunSequence("lvi/clio.yaml", "lvi", sim::ScenePreset::kTunnel, sim::MotionKind::kStraight, 20.0,
                                    seed, {"estimator.degenerate_remap=false", "map.max_plane_thickness=1"});
    const Outcome on = RunSequence("lvi/clio.yaml", "lvi", sim::ScenePreset::kTunnel, sim::MotionKind::kStraight, 20.0, seed,
                                   {"map.max_plane_thickness=1"});
    std::printf("tunnel 20 s seed %u, %.1f m: end drift %.3f m without the remapping, %.3f m with it\n", seed, on.path,
                off.end_drift, on.end_drift);
    EXPECT_GT(on.path, 80.0);
    EXPECT_LT(on.end_drift, 0.02 * on.path);
    off_sum += off.end_drift;
    on_sum += on.end_drift;
  }
  EXPECT_LT(on_sum, 0.6 * off_sum);
}

TEST(Degeneracy, ACorridorIsReportedAlongItsAxisInOneSpan) {
  // NTU VIRAL's horizontal Ouster on a drone flying along an 8 m corridor: walls, floor and
  // ceiling, a pillar every 12-20 m and a door frame every 25-40 m. The pillars passing through
  // the beams lift the ratio above the bound for a window or two at a time: one span still.
  const Outcome r =
      RunSequence("viral/clio.yaml", "viral", sim::ScenePreset::kCorridor, sim::MotionKind::kDroneStraight, 12.0, 1);
  const estimator::Timing& t = r.timing;
  std::printf("corridor 12 s: %lld of %lld windows degenerate in %zu spans, smallest ratio %.4f, end drift %.3f m\n",
              static_cast<long long>(t.degenerate_windows), static_cast<long long>(t.windows), t.degenerate_spans.size(),
              t.min_translation_ratio, r.end_drift);
  ASSERT_EQ(t.degenerate_spans.size(), 1u);
  const estimator::Timing::DegenerateSpan& span = t.degenerate_spans.front();
  EXPECT_LT(span.begin_ns - r.first_pose_ns, SecToNs(1.0));
  // The corridor runs along the simulator's x (the drone weaves up to 1.2 m across it).
  const double cos_angle = std::abs((r.q_align * span.axis).x());
  std::printf("the span's axis %.1f degrees off the corridor's\n", std::acos(std::min(1.0, cos_angle)) * 180.0 / M_PI);
  EXPECT_GT(cos_angle, std::cos(5.0 * M_PI / 180.0));
  EXPECT_GT(t.degenerate_windows, 8 * t.windows / 10);
}

TEST(Degeneracy, PlanesMixingTwoSurfacesNoLongerDragAlongTheCorridor) {
  // map.max_plane_thickness: near a wall's edge with the floor or the ceiling, five neighbours
  // from both surfaces pass map.plane_threshold (0.1 m) yet fit a plane tilted out of both, a
  // third of them facing the axis; in a corridor they are most of what the LiDAR says along it.
  // Measured (in memory, 30 s, 41 m, end drift with the first pose aligned), off / on: seeds 1-3
  // 0.765 / 0.103, 0.070 / 0.057, 0.738 / 0.147 m (sums 1.57 / 0.31 m) at 928b42e; earlier, seeds
  // 4 and 5 1.130 / 0.905 and 1.027 / 0.222 m.
  double off_sum = 0.0, on_sum = 0.0;
  for (const uint32_t seed : {1u, 2u, 3u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const Outcome off = RunSequence("viral/clio.yaml", "viral", sim::ScenePreset::kCorridor,
                                    sim::MotionKind::kDroneStraight, 30.0, seed, {"map.max_plane_thickness=1"});
    const Outcome on =
        RunSequence("viral/clio.yaml", "viral", sim::ScenePreset::kCorridor, sim::MotionKind::kDroneStraight, 30.0, seed);
    std::printf("corridor 30 s seed %u, %.1f m: end drift %.3f m without the thickness check, %.3f m with it\n", seed,
                on.path, off.end_drift, on.end_drift);
    off_sum += off.end_drift;
    on_sum += on.end_drift;
  }
  EXPECT_LT(on_sum, 0.5 * off_sum);
}

TEST(Degeneracy, ACampusDriveAndAStreetsDriveAreNotReported) {
  for (const auto& [name, scene, motion] :
       {std::tuple{"campus", sim::ScenePreset::kCampus, sim::MotionKind::kVehicle},
        std::tuple{"streets", sim::ScenePreset::kStreets, sim::MotionKind::kStraight}}) {
    SCOPED_TRACE(name);
    const Outcome r = RunSequence("lvi/clio.yaml", "lvi", scene, motion, 12.0, 2);
    std::printf("%s 12 s: %lld of %lld windows degenerate, smallest ratio %.4f, APE %.4f m\n", name,
                static_cast<long long>(r.timing.degenerate_windows), static_cast<long long>(r.timing.windows),
                r.timing.min_translation_ratio, r.ape);
    // Measured: smallest ratios 0.30 (campus) and 0.12 (streets), against the bound 0.02.
    EXPECT_EQ(r.timing.degenerate_windows, 0);
    EXPECT_TRUE(r.timing.degenerate_spans.empty());
  }
}

TEST(Degeneracy, AHallFlightIsReportedOnlyOnTheGroundAndAlongTheVertical) {
  // NTU VIRAL's horizontal 16-beam Ouster on a drone standing on the floor: the floor at grazing
  // angles, the ceiling beyond the beams, so the walls and pillars (horizontal normals) are about
  // all it sees until the drone has climbed.
  const Outcome r = RunSequence("viral/clio.yaml", "viral", sim::ScenePreset::kHall, sim::MotionKind::kDrone, 12.0, 2);
  std::printf("hall 12 s: %lld of %lld windows degenerate, smallest ratio %.4f, APE %.4f m\n",
              static_cast<long long>(r.timing.degenerate_windows), static_cast<long long>(r.timing.windows),
              r.timing.min_translation_ratio, r.ape);
  for (const auto& d : r.timing.degenerate_spans) {
    std::printf("  span %.2f-%.2f s after the first pose, axis (%.2f, %.2f, %.2f), ratio %.4f\n",
                NsToSec(d.begin_ns - r.first_pose_ns), NsToSec(d.end_ns - r.first_pose_ns), d.axis.x(), d.axis.y(),
                d.axis.z(), d.min_ratio);
    // Measured: one span, 0.12-2.16 s, along (0.01, 0.00, 1.00). The motion starts at 1.5 s and
    // the drone climbs from 0.4 to 2 m over the following seconds.
    EXPECT_LT(d.end_ns - r.first_pose_ns, SecToNs(3.0));
    EXPECT_GT(std::abs(d.axis.z()), 0.99);
  }
  EXPECT_LT(r.timing.degenerate_windows, r.timing.windows / 4);
}

}  // namespace
}  // namespace clic
