// A reprojection factor that cannot be evaluated must never fail a window's solve (issue 22).
//
// The cause, found on a hand-held walk through a hall with the LVI-SAM layout's fisheye (MEI,
// xi = 1.99: it projects points up to 120 deg off its axis): a KLT track that slid onto another
// surface and was seen again in a keyframe seconds after its anchor, once the camera had walked
// past the landmark it was triangulated as (126 deg off the axis). Ceres fails a solve whose
// initial state does not evaluate; the window kept its initial values, and the next windows,
// which saw the same track, failed too: three in a row were a divergence and the run was reset.
// It happened with the true time offsets given as well; with estimator.opt_time_offset the
// rotation alignment moves t_C by up to camera.time_offset_search_s before the factors are made,
// and a window whose offset step is clamped is solved again from a new state: every solve's
// initial state must evaluate.
//
// Here the camera is a synthetic front end (no rendering): scene points found by ray casting from
// a grid of pixels, followed by projection while they are in view and not occluded, each with its
// own id. One track is made to slide: a close point is followed until it leaves the view, and once
// the camera has passed it (more than 125 deg off the axis) its id comes back on another surface,
// at the image centre. Sequence: LVI-SAM layout, hall, hand-held walk, a 16 cm LiDAR lever arm.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <optional>

#include "clic/common/config.h"
#include "clic/estimator/estimator.h"
#include "clic/estimator/options_io.h"
#include "clic/sim/simulator.h"
#include "support/scene_truth.h"
#include "support/sim_feeder.h"

namespace clic {
namespace {

constexpr double kDurationS = 14.0;
constexpr double kSlideAfterS = 5.0;  ///< the sliding track is picked among the tracks of this time

/// Feeds IMU and LiDAR as the simulator makes them and, at the camera's rate (clocked by the IMU
/// samples), synthetic tracked frames of the true scene, one of whose tracks slides.
class SyntheticFrontEnd : public test::Feeder {
 public:
  SyntheticFrontEnd(estimator::Estimator* est, const sim::Simulator& sim, int64_t base, double camera_offset_s)
      : Feeder(est, base), est_(est), sim_(sim), base_(base), camera_offset_ns_(SecToNs(camera_offset_s)) {
    std::string error;
    model_ = visual::MakeCameraModel(sim.Layout().camera.params, &error);
    EXPECT_TRUE(model_) << error;
    period_ns_ = SecToNs(1.0 / sim.Layout().camera.rate_hz);
  }
  void Imu(const sim::ImuSample& s, int64_t stamp_ns, int64_t record_ns) override {
    Feeder::Imu(s, stamp_ns, record_ns);
    const int64_t t = stamp_ns - base_;  // the IMU's stamps are exact here: true time
    while (next_frame_ns_ <= t) {
      Frame(next_frame_ns_);
      next_frame_ns_ += period_ns_;
    }
  }
  bool slid() const { return slid_emitted_ > 0; }

 private:
  struct Track {
    Eigen::Vector3d p_w;
    int frames = 0;
  };
  Eigen::Isometry3d CameraPose(int64_t t_ns) const {
    const auto pose = sim_.GroundTruth().PoseAt(t_ns);
    return Eigen::Translation3d(pose->p_w_b) * pose->q_w_b * sim_.Layout().camera.T_imu_cam;
  }
  bool InView(const Eigen::Isometry3d& T_w_c, const Eigen::Vector3d& p_w, Eigen::Vector2d* uv) const {
    const Eigen::Vector3d p_c = T_w_c.inverse() * p_w;
    if (p_c.z() < 0.2 * p_c.norm() || !model_->Project(p_c, uv)) return false;  // within ~78 deg of the axis
    if (uv->x() < 8 || uv->y() < 8 || uv->x() > model_->Width() - 8 || uv->y() > model_->Height() - 8) return false;
    const auto seen = test::SurfacePoint(sim_, *model_, T_w_c, *uv);
    return seen && (*seen - p_w).norm() < 0.01 * p_c.norm() + 0.01;  // not occluded
  }
  void Frame(int64_t t_ns) {
    if (!sim_.GroundTruth().PoseAt(t_ns)) return;
    const Eigen::Isometry3d T_w_c = CameraPose(t_ns);
    visual::TrackedFrame f;
    f.t_ns = base_ + t_ns + camera_offset_ns_;
    for (auto it = tracks_.begin(); it != tracks_.end();) {
      Eigen::Vector2d uv;
      if (InView(T_w_c, it->second.p_w, &uv)) {
        f.features.push_back({it->first, uv, ++it->second.frames});
        ++it;
      } else {
        it = tracks_.erase(it);
      }
    }
    for (int gy = 0; gy < 8 && tracks_.size() < 120; ++gy) {  // new tracks on a grid
      for (int gx = 0; gx < 10 && tracks_.size() < 120; ++gx) {
        const Eigen::Vector2d uv(model_->Width() * (gx + 0.5 + 0.3 * ((seed_ += 7) % 5 - 2) / 5.0) / 10.0,
                                 model_->Height() * (gy + 0.5) / 8.0);
        bool near = false;
        for (const auto& feature : f.features) near = near || (feature.uv - uv).norm() < 25.0;
        const auto p = near ? std::nullopt : test::SurfacePoint(sim_, *model_, T_w_c, uv);
        Eigen::Vector2d check;
        if (!p || !InView(T_w_c, *p, &check)) continue;
        tracks_[next_id_] = {*p, 1};
        f.features.push_back({next_id_++, check, 1});
      }
    }
    Slide(t_ns, T_w_c, &f);
    est_->AddTrackedFrame(f);
    Drain();
  }
  /// The sliding track: the closest track at kSlideAfterS, seen again at the image centre once the
  /// camera has passed its point.
  void Slide(int64_t t_ns, const Eigen::Isometry3d& T_w_c, visual::TrackedFrame* f) {
    if (!slide_id_ && NsToSec(t_ns) >= kSlideAfterS) {
      double best = 1e9;
      for (const auto& [id, track] : tracks_) {
        const double d = (T_w_c.inverse() * track.p_w).norm();
        if (track.frames >= 4 && d > 1.5 && d < best) best = d, slide_id_ = id, slide_p_w_ = track.p_w;
      }
    }
    if (!slide_id_ || tracks_.count(*slide_id_)) return;  // still followed truly
    const Eigen::Vector3d p_c = (T_w_c.inverse() * slide_p_w_).normalized();
    if (slid_emitted_ == 0 && p_c.z() > std::cos(125.0 * M_PI / 180.0)) return;  // not passed yet
    f->features.push_back({*slide_id_, Eigen::Vector2d(model_->Width() / 2.0, model_->Height() / 2.0), 99});
    ++slid_emitted_;
  }

  estimator::Estimator* est_;
  const sim::Simulator& sim_;
  int64_t base_, camera_offset_ns_, period_ns_ = 0, next_frame_ns_ = 0;
  std::unique_ptr<visual::CameraModel> model_;
  std::map<uint64_t, Track> tracks_;
  uint64_t next_id_ = 1;
  unsigned seed_ = 1;
  std::optional<uint64_t> slide_id_;
  Eigen::Vector3d slide_p_w_ = Eigen::Vector3d::Zero();
  int slid_emitted_ = 0;
};

struct Outcome {
  estimator::Timing timing;
  bool diverged = false;
  bool slid = false;
  double ape = 0.0;
};

sim::SimulatorOptions Sequence() {
  sim::SimulatorOptions o;
  o.layout = "lvi";
  o.scene = sim::ScenePreset::kHall;
  o.motion.kind = sim::MotionKind::kHandheld;
  o.motion.duration_s = kDurationS;
  o.seed = 1;
  o.camera = false;  // the synthetic front end makes the frames
  o.lidar_lever_arm = Eigen::Vector3d(0.05, -0.03, -0.15);
  return o;
}

/// camera_offset_s: the images' stamps are off the true time by this (the config's t_C stays 0).
Outcome RunWithSlidingTrack(double camera_offset_s, bool calibrate) {
  const sim::SimulatorOptions o = Sequence();
  sim::Simulator sim;
  std::string error;
  EXPECT_TRUE(sim.Init(o, &error)) << error;
  Config cfg = Config::FromFile(std::string(CLIC_SOURCE_DIR) + "/config/lvi/clic.yaml");
  cfg.ApplyOverrides({"lidars.0.T_imu_lidar=[-1, 0, 0, 0.05, 0, 1, 0, -0.03, 0, 0, -1, -0.15, 0, 0, 0, 1]",
                      std::string("estimator.opt_time_offset=") + (calibrate ? "true" : "false")});
  estimator::Estimator est(estimator::LoadEstimatorOptions(cfg), Logger(nullptr, LogLevel::kError));
  SyntheticFrontEnd feeder(&est, sim, o.start_stamp_ns, camera_offset_s);
  sim.Run(&feeder);
  for (const auto& p : est.TakeRemainingPoses()) feeder.poses.push_back(p);
  Outcome out;
  out.timing = est.Timings();
  out.diverged = est.Diverged().has_value();
  out.slid = feeder.slid();
  out.ape = feeder.poses.empty() ? 1e9 : test::Ape(feeder.poses, sim.GroundTruth(), o.start_stamp_ns);
  return out;
}

void ExpectNoFailure(const Outcome& r, const char* what) {
  std::printf("%s: APE %.4f m, %lld solves failed, %lld observations dropped as unprojectable, %zu resets\n", what,
              r.ape, static_cast<long long>(r.timing.failed_solves),
              static_cast<long long>(r.timing.visual_unprojectable), r.timing.resets.size());
  ASSERT_TRUE(r.slid) << "the sliding track never came back: the test did not test";
  EXPECT_GE(r.timing.visual_unprojectable, 1) << "the slid observation reached no factor";
  EXPECT_EQ(r.timing.failed_solves, 0);
  EXPECT_FALSE(r.diverged);
  // Measured: 1.8, 2.9 and 2.3 mm, 26-34 observations of the slid track dropped. Without
  // DropUnprojectable each run diverged at the first window that saw it: three solves failed in a
  // row ("Residual and Jacobian evaluation failed"), the estimator stopped there.
  EXPECT_LT(r.ape, 0.01);
}

TEST(VisualOutliers, ATrackSeenBehindTheCameraIsDroppedBeforeTheSolveWithTheOffsetsGiven) {
  ExpectNoFailure(RunWithSlidingTrack(0.0, false), "offsets given");
}

TEST(VisualOutliers, ATrackSeenBehindTheCameraFailsNoSolveWhileTheOffsetsAreEstimatedFromEitherEndOfTheSearch) {
  // t_C 45 ms either side: the rotation alignment moves it by nearly camera.time_offset_search_s.
  for (const double offset : {-0.045, 0.045}) {
    ExpectNoFailure(RunWithSlidingTrack(offset, true), offset < 0 ? "t_C +45 ms, calibrated" : "t_C -45 ms, calibrated");
  }
}

}  // namespace
}  // namespace clic
