#pragma once
/// The continuous-time fixed-lag smoother: LiDAR-inertial (CLIO with one LiDAR, CLIO2 with more;
/// paper Sec. IV, V-A, V-C1) and, with a camera, LiDAR-inertial-camera (CLIC, CLIC2; Sec. V-B).
/// Fed with plain structs in time order; owns the trajectory, the biases, the marginalization
/// prior, the local map and the visual keyframe window.
///
/// Windows: window w covers [T_w, T_w+1), T_w = t0 + w * eta * dt, and is solved once every
/// LiDAR has delivered its points up to T_w+1 and the IMU has passed it. Its active control
/// points are the knots w*eta .. w*eta + eta + 2 (Eq. 26: eta + k - 1 of them). After the solve,
/// the eta oldest of them and the previous window's bias leave: they are marginalized into a
/// prior on the 3 knots the next window shares and on the current bias.
///
/// Camera (visual_update.cpp): each image is tracked when it arrives (the gyro predicts the
/// features' motion; on a thread of its own with camera.frontend_thread); a window takes the
/// frames exposed before its end into the keyframe window, marginalizes the landmarks of a
/// keyframe that leaves it into a prior folded into the next LI prior, triangulates landmarks from
/// the current spline, and adds reprojection factors to the same problem. Only the window's
/// control points move; other knots that visual factors touch are held constant (paper Sec. V-B2).
#include <cmath>
#include <condition_variable>
#include <deque>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <ceres/loss_function.h>
#include <ceres/manifold.h>

#include "clic/common/log.h"
#include "clic/common/types.h"
#include "clic/estimator/imu_residual_noise.h"
#include "clic/estimator/options.h"
#include "clic/factor/marginalization.h"
#include "clic/loop/loop_closure.h"
#include "clic/spline/fit.h"
#include "clic/visual/feature_tracker.h"
#include "clic/visual/keyframe_window.h"
#include "clic/visual/time_alignment.h"

namespace ceres {
class Problem;
}

namespace clic::estimator {

/// Accumulated wall time per stage (s) and counters.
struct Timing {
  std::map<std::string, double> stage_s;
  int windows = 0;
  int64_t lidar_factors = 0;
  int64_t imu_factors = 0;
  int64_t solves = 0, solver_iterations = 0, unconverged = 0;
  int64_t failed_solves = 0;  ///< solves that ended in FAILURE or with an unusable solution
  int64_t still_windows = 0;  ///< windows held still after the static initialization
  int64_t images = 0, visual_factors = 0, visual_outliers = 0, landmarks_triangulated = 0;
  /// Of the outliers: observations whose landmark could not be projected into their frame at the
  /// start of a solve (behind or beside a fisheye's projectable region; see DropUnprojectable).
  int64_t visual_unprojectable = 0;
  int64_t landmarks_lidar_depth = 0;  ///< of those, with a depth prior from the LiDAR map
  /// imu.adaptive_noise: the IMU factors' sigmas over the white noise, summed over the windows
  /// (mean = sum / windows) and their largest.
  double imu_gyro_scale_sum = 0.0, imu_accel_scale_sum = 0.0, imu_gyro_scale_max = 1.0, imu_accel_scale_max = 1.0;
  int64_t landmarks_persistent = 0;   ///< far landmarks kept past their anchor (visual.persistent_min_depth)
  int64_t persistent_observations = 0;
  /// The visual front end ran on its own thread: its time overlaps the others' (not in the wall time).
  bool frontend_thread = false;
  /// estimator.opt_time_offset: the time offsets after each window (window end, t_I, t_C; s) and
  /// whether they were estimated in it (after estimator.time_offset_delay_s).
  struct TimeOffsets {
    int64_t t_ns;
    double imu, camera;
    bool estimated;
  };
  std::vector<TimeOffsets> time_offsets;
  /// estimator.time_offset_rerun (Session): the data time (s from the first message) at which the
  /// run started again with the settled offsets, and the windows the first run had solved.
  std::optional<double> restart_data_s;
  int first_run_windows = 0;
  /// loop.enable: every accepted loop, and how many candidates were verified and refused.
  struct Loop {
    int64_t t_ns = 0;                      ///< end of the window after which it was applied
    int64_t current_ns = 0, match_ns = 0;  ///< the two keyscans' times
    Eigen::Vector3d p_current = Eigen::Vector3d::Zero(), p_match = Eigen::Vector3d::Zero();  ///< corrected
    double rms = 0.0, inlier_ratio = 0.0;  ///< ICP fitness
    double correction_m = 0.0, correction_rad = 0.0;  ///< of the current keyscan's pose
    double icp_s = 0.0, graph_s = 0.0, spline_s = 0.0, apply_s = 0.0;
    double wall_s = 0.0;          ///< from the start of the verification to its application
    int windows_meanwhile = 0;    ///< windows the odometry solved meanwhile
  };
  std::vector<Loop> loops;
  int64_t loop_candidates = 0, loop_refusals = 0;
  /// Faults met (each reported once in the log; counted here): IMU gaps beyond
  /// health.max_imu_gap_s, windows a LiDAR or the camera was silent in, scans and images dropped
  /// for a clock far off the IMU's.
  int64_t imu_gaps = 0, lidar_silent_windows = 0, camera_silent_windows = 0, clock_skew_drops = 0;
  /// Session: every time the run started over (a divergence, or time going back).
  struct Reset {
    int64_t t_ns = 0;   ///< stamp of the message that triggered it (or the diverged window's end)
    std::string cause;  ///< "velocity", "bias", "nonfinite", "solver", "association", "imu-only", "time-jump"
    std::string what;   ///< the log line's detail
    bool seeded = false;  ///< re-initialized from the last healthy state (else a static initialization)
  };
  std::vector<Reset> resets;
  double Total() const {
    double t = 0.0;
    for (const auto& [name, s] : stage_s) t += s;
    return t;
  }
};

class Estimator {
 public:
  Estimator(const EstimatorOptions& options, Logger logger);
  ~Estimator();

  /// Measurements, in time order per sensor (older or duplicated ones are dropped and counted).
  void AddImu(const ImuSample& s);
  void AddScan(const LidarScan& scan);
  /// A scan's planar points (lidar::ExtractPlanarScan with options.features), in place of AddScan.
  void AddPlanarScan(lidar::PlanarScan scan);
  /// CLIC: an image (its stamp on the camera clock); ignored without a camera in the options.
  void AddImage(const Image& image);
  /// CLIC with an external front end: the features of an image (stamp on the camera clock, pixels
  /// as measured), in place of AddImage.
  void AddTrackedFrame(const visual::TrackedFrame& frame);
  /// estimator.time_offset_rerun (Session): the tracked frames it takes are kept for
  /// TakeTrackedFrames (off: none are, and those kept are dropped).
  void RecordTrackedFrames(bool on);
  /// The tracked frames taken since the last call (with RecordTrackedFrames), oldest first.
  std::vector<visual::TrackedFrame> TakeTrackedFrames();
  /// Waits until the front end's thread has tracked every image it was given (they are taken).
  void FinishTracking() { AwaitFrames(std::numeric_limits<int64_t>::max()); }
  /// Hands the image tracker over (with its last image and its feature ids) to an estimator that
  /// goes on from here (AdoptTracker): after FinishTracking, its thread stops; no image after.
  std::unique_ptr<visual::FeatureTracker> ReleaseTracker();
  void AdoptTracker(std::unique_ptr<visual::FeatureTracker> tracker) { tracker_ = std::move(tracker); }
  /// Solves every window whose data is complete; returns how many were solved.
  int Process();

  /// IMU poses (world frame, z up) at the output rate that will not change any more, oldest
  /// first; each pose is returned once.
  std::vector<spline::TimedPose> TakeFinalPoses();
  /// At the end of the data: also the poses of the last solved window that are not final.
  std::vector<spline::TimedPose> TakeRemainingPoses();

  /// The state at the end of the last solved window (for prediction past it).
  struct State {
    int64_t t_ns = 0;
    Eigen::Quaterniond q_w_i = Eigen::Quaterniond::Identity();
    Eigen::Vector3d p_w_i = Eigen::Vector3d::Zero();
    Eigen::Vector3d v_w = Eigen::Vector3d::Zero();
    Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();
    Eigen::Vector3d accel_bias = Eigen::Vector3d::Zero();
    Eigen::Vector2d gravity_tilt = Eigen::Vector2d::Zero();
  };
  std::optional<State> LatestState() const;
  /// Divergence (health.*): a window's state beyond physical bounds, its solve failed, the map
  /// alignment lost or the IMU alone for too long. The estimator then solves no more windows and
  /// emits no more poses (those final before the diverged window are still taken); the Session
  /// starts a new one. cause: see Timing::Reset.
  struct Divergence {
    int64_t t_ns = 0;  ///< end of the window it was detected in
    std::string cause, what;
  };
  const std::optional<Divergence>& Diverged() const { return divergence_; }
  /// The state at the end of the last window that passed every health check (nullopt: none yet).
  const std::optional<State>& LastHealthyState() const { return healthy_; }
  /// Starts the trajectory from this state instead of a static initialization (a re-initialization
  /// after a divergence); call before any measurement.
  void Seed(const InitialState& state);
  /// A keyscan that entered the local map: its end time, the IMU pose then, its world points.
  struct NewKeyscan {
    int64_t t_ns = 0;
    Eigen::Isometry3d T_w_i = Eigen::Isometry3d::Identity();
    std::vector<Eigen::Vector3d> points_w;
  };
  /// The keyscans that entered the local map since the last call.
  std::vector<NewKeyscan> TakeNewKeyscans();
  /// The most recent scan with final poses, deskewed into the world frame (each point with the
  /// pose at its own time), and its end time.
  const std::vector<Eigen::Vector3d>& LastScanWorld() const { return last_scan_w_; }
  int64_t LastScanEndNs() const { return last_scan_end_ns_; }

  bool Initialized() const { return trajectory_.has_value(); }
  /// For a run that solved no window: why (the IMU initialization's status, or no LiDAR scan or
  /// image after it). Empty once a window has been solved.
  std::string StartupStatus() const;
  const spline::CubicTrajectory* Trajectory() const { return trajectory_ ? &*trajectory_ : nullptr; }
  const Timing& Timings() const { return timing_; }
  const lidar::LocalMap& Map() const;
  bool HasCamera() const { return camera_ != nullptr; }
  /// The features of the last tracked image (empty without a camera).
  const visual::TrackedFrame& LastTrackedFrame() const { return last_tracked_; }
  /// World positions of the triangulated landmarks of the keyframe window.
  std::vector<Eigen::Vector3d> Landmarks() const;
  /// The current biases (of the last solved window).
  Eigen::Vector3d GyroBias() const;
  Eigen::Vector3d AccelBias() const;
  /// Gravity in the world frame (m/s^2): -z tilted by the estimated tilt.
  Eigen::Vector3d Gravity() const;
  /// IMU samples dropped: not finite, unstamped, saturated, or not newer than the previous one.
  int64_t DroppedImu() const { return dropped_imu_; }
  /// The current time offsets t_I and t_C (s; the configured ones until they are estimated).
  double ImuTimeOffset() const { return imu_time_offset_; }
  double CameraTimeOffset() const { return camera_time_offset_; }
  /// estimator.opt_time_offset: t_I moved by less than 0.5 ms over the last second of windows that
  /// estimated it, and t_C (with a camera) has been aligned by rotation and still follows t_I or,
  /// since it stopped, moved by less than that too.
  bool TimeOffsetsSettled() const;
  /// estimator.time_offset_rerun (Session): the configured offsets are what the data up to t_ns
  /// (LiDAR clock) settled on. They are held over it (estimated again from the same data they
  /// would only take the first motion's pull again) and estimated after it; t_C is not aligned
  /// by rotation again.
  void HoldTimeOffsetsUntil(int64_t t_ns) {
    hold_offsets_until_ns_ = t_ns;
    camera_time_aligned_ = true;
  }
  /// Every pose emitted so far, again from the current trajectory (after loop corrections).
  std::vector<spline::TimedPose> CorrectedPoses() const;
  /// loop.enable: every keyscan's time and IMU pose, as corrected by the loops so far (oldest first).
  std::vector<std::pair<int64_t, Eigen::Isometry3d>> KeyscanPoses() const;
  /// loop.enable: waits for a loop correction in progress and applies it.
  void FinishLoops();
  /// Whether the gravity's tilt is a state (estimator.gravity_tilt_sigma > 0) or held at zero.
  bool EstimatesGravity() const { return o_.gravity_tilt_sigma > 0.0; }

 private:
  struct Bias {
    Eigen::Vector3d gyro = Eigen::Vector3d::Zero();
    Eigen::Vector3d accel = Eigen::Vector3d::Zero();
  };
  struct Pending {  ///< a scan waiting for final poses to enter the map
    int lidar;
    int64_t end_ns;
    std::vector<LidarPoint> points;
  };
  struct Window;  // the factors of one window (defined in window.h)
  struct Frame {  ///< a tracked image waiting for its window
    int64_t t_ns;  ///< stamp (camera clock)
    std::vector<uint64_t> ids;
    std::vector<Eigen::Vector2d> uv;
    std::vector<Eigen::Vector3d> bearings;
  };

  int64_t WindowStart(int64_t w) const { return t0_ + w * window_ns_; }
  bool Ready(int64_t w) const;
  /// The trajectory starts at this initial state (static initialization or Seed).
  void StartAt(const InitialState& init);
  /// After a solve: the IMU factors' residuals update the noise of the next window's.
  void UpdateImuNoise(const Window& win);
  /// After a solve: the health checks (health.*), the silent sensors' reports, the last healthy state.
  void CheckHealth(const Window& win);
  /// Its parts: the sensors silent in this window (logged, counted) ...
  void ReportSilentSensors(const Window& win);
  /// ... and the share of LiDAR points associated against the usual one: true if it is low
  /// (bad_association_s_ counts how long).
  bool TrackAssociation(const Window& win);
  void Diverge(int64_t t_ns, const std::string& cause, const std::string& what);
  void Solve(int64_t w);
  /// The window's IMU samples and LiDAR points (those taken from the buffers; thinned to
  /// max_points_per_window).
  void CollectMeasurements(Window* win);
  /// After a solved window: time_offsets.csv's row and the last second's estimates (settling).
  void RecordTimeOffsets(const Window& win);
  void ExtendAndInitialize(int64_t w, Window* win);
  // Its parts, in the order their factors are added:
  void AddImuFactors(int64_t w, Window* win);  ///< one per sample
  void BridgeImuGap(Window* win);              ///< a weak constant velocity through an IMU gap
  void HoldStill(Window* win);                 ///< zero velocity while standing still
  void AnchorFirstWindow(Window* win);         ///< the initial pose, velocity, biases, tilt (and offsets)
  /// Fig. 5: the new control points alone, from the IMU factors and the velocity it integrates to.
  void InitializeNewKnots(int64_t w, int64_t first_new, size_t num_imu, Window* win);
  void Associate(Window* win) const;
  /// Whether the sensor still stands as in its static initialization (latched off at the first motion).
  bool StillStanding(const Window& win);
  void Optimize(Window* win, int max_iterations);
  /// The window's factors in a Ceres problem, with the time offsets in `held` held constant.
  void BuildProblem(const Window& win, const std::set<const double*>& held, ceres::Problem* problem);
  /// Marginalize's parts: the oldest eta control points, the previous bias, the persistent
  /// landmarks lost in this window ...
  std::vector<double*> BlocksToMarginalize(const Window& win);
  /// ... and, with smoothing, the reprojection factors on those knots in the conditional (their
  /// landmarks, the held knots and the camera's blocks constant).
  void HoldInConditional(const Window& win, const std::set<double*>& knots, factor::Marginalizer* m);
  void Marginalize(Window* win);
  /// The backward pass of the fixed-lag smoother over the conditionals in smoothing_.
  void Smooth();
  void UpdateMap(int64_t final_ns);
  void EmitPoses(int64_t until_ns, std::vector<spline::TimedPose>* out);
  // visual_update.cpp
  /// Whether an image stamp is newer than the last one (logs and counts the drop otherwise).
  bool NewerImage(int64_t t_ns);
  /// Decodes a compressed image and checks its size against the camera's (either thread); false
  /// with a log key and the reason if it must be dropped.
  bool DecodeAndCheck(Image* image, std::string* key, std::string* error) const;
  bool SizeFits(const Image& image, std::string* error) const;  ///< of a decoded image
  void DropImage(const std::string& key, const std::string& error);
  /// Takes the features of an accepted image into the frames waiting for their window.
  void AddFrame(visual::TrackedFrame tracked);
  /// The front-end thread: tracks the queued images in order.
  void TrackerLoop();
  /// Adds the frames the thread has tracked; waits until every queued image exposed before
  /// end_ns is among them (end_ns = min: no waiting).
  void AwaitFrames(int64_t end_ns);
  /// The camera's calibration blocks, held in every problem: q_IC, t_IC, t_C.
  /// The camera's calibration blocks the priors hold: the extrinsic, and t_C unless
  /// estimator.opt_time_offset (then t_C is in the priors from the start, see Marginalize).
  std::vector<double*> CameraBlocksHeldInPriors() {
    std::vector<double*> held = {q_ic_.coeffs().data(), t_ic_.data()};
    if (!o_.opt_time_offset) held.push_back(&camera_time_offset_);
    return held;
  }
  void UpdateVisualWindow(Window* win);
  void MarginalizeOldestKeyframe(Window* win);
  void Triangulate();
  /// visual.lidar_depth_sigma: the prior on a new landmark's inverse distance from the local map.
  void LidarDepth(const Eigen::Isometry3d& T_w_c, const Eigen::Vector3d& bearing, const Eigen::Vector3d& p_w,
                  visual::Landmark* l) const;
  void AddVisualFactors(Window* win);
  /// visual.persistent_min_depth: a far landmark of the oldest keyframe becomes persistent (true)
  /// instead of being marginalized; the observations of later frames; their outliers and losses.
  bool MakePersistent(uint64_t id, const visual::Landmark& l, int64_t newest_ns);
  void AddPersistentFactors(Window* win);
  void CheckPersistent(Window* win);
  /// The reprojection residual of a landmark's observation k, in the held-frames form when both
  /// frames lie before the window; knots: the spline knots it touches (none when held).
  struct VisualResidual {
    std::unique_ptr<ceres::CostFunction> cost;
    std::vector<double*> blocks;
    std::vector<int64_t> knots;
  };
  /// The observations' times on the knot grid; false if one is off the spline or none touches an
  /// active control point (first_knot on).
  bool ObservationTimes(const visual::Landmark& l, int64_t first_knot, std::vector<factor::SplineTime>* times) const;
  VisualResidual MakeVisualResidual(visual::Landmark& l, size_t k, const std::vector<factor::SplineTime>& times,
                                    int64_t first_knot);
  void RemoveVisualOutliers(Window* win);
  /// Drops the reprojection factors that do not evaluate at the current state (the landmark
  /// outside its frame's projectable region: an outlier track), and their observations; before
  /// every solve, whose initial state must evaluate.
  void DropUnprojectable(Window* win);
  void SlideVisualWindow(Window* win);
  std::optional<Eigen::Isometry3d> CameraPose(int64_t stamp_ns) const;
  std::optional<double> TransferAnchor(const visual::Landmark& l) const;
  std::optional<Eigen::Quaterniond> GyroRotation(int64_t from_ns, int64_t to_ns) const;
  int64_t ImageTime(int64_t stamp_ns) const;
  /// Before the first window that estimates t_C: the coarse alignment by rotation
  /// (visual::AlignCameraTime), which moves t_C there if it finds a clear minimum. What it finds
  /// is t_C relative to t_I: until t_I has settled, t_C follows it (held in the solves).
  void AlignCameraTimeOffset(Window* win);
  /// Whether t_I was estimated over the last second and moved by less than 0.5 ms in it.
  bool ImuTimeOffsetSettled() const;
  size_t WindowsPerSecond() const { return static_cast<size_t>(std::ceil(1.0 / NsToSec(window_ns_))); }
  /// Keeps the rays tracked from the previous image for AlignCameraTimeOffset.
  void CollectRayPair(const Frame& f);
  /// An IMU sample's time on the LiDAR's clock (its stamp + t_I).
  int64_t ImuTime(int64_t stamp_ns) const { return stamp_ns + SecToNs(imu_time_offset_); }
  /// Whether t_I is a state in window w (estimator.opt_time_offset, after its delay).
  bool EstimatesTimeOffset(int64_t w) const;
  /// The information the window's IMU factors hold on t_I at its initial state (s^-2: sum of the
  /// whitened residuals' squared derivatives). Standing still, or turning at a constant rate, it
  /// is ~0: the offsets are held in such a window instead of wandering with the prior's walk.
  double TimeOffsetInformation(const Window& win) const;
  /// The pixel noise of an observation made this long after its anchor's (visual.track_drift_px).
  double ObsSigma(int64_t anchor_ns, int64_t frame_ns) const;
  Bias& BiasOf(int64_t w) { return biases_[static_cast<size_t>(w - bias_base_)]; }

  EstimatorOptions o_;
  Logger log_;
  ImuInitializer initializer_;
  ImuResidualNoise imu_noise_;  ///< the IMU factors' noise (imu.adaptive_noise)
  std::optional<InitialState> init_;
  bool still_ = true;  ///< no motion since the static initialization (init.motion_sigmas)
  /// Start of the window the first motion was seen in (a seeded start: its start); the time
  /// offsets are estimated from estimator.time_offset_delay_s after it.
  std::optional<int64_t> first_motion_ns_;
  std::optional<spline::CubicTrajectory> trajectory_;
  int64_t t0_ = 0, dt_ns_, window_ns_;
  double InvKnotDt() const { return 1e9 / static_cast<double>(dt_ns_); }  ///< 1 / knot spacing (1/s)
  int64_t next_window_ = 0;
  std::deque<ImuSample> imu_;
  std::vector<std::deque<LidarPoint>> features_;  ///< per LiDAR, time-sorted, not yet in a window
  std::vector<int64_t> lidar_end_ns_;             ///< per LiDAR: end of the last scan
  std::deque<Pending> pending_;
  std::deque<Bias> biases_;
  int64_t bias_base_ = 0;
  std::unique_ptr<factor::PriorFactor> prior_;
  /// The conditionals of the last marginalizations within the smoothing lag, oldest first, and
  /// which of their marginalized blocks are control points (written back; biases are not).
  struct Smoothing {
    factor::Conditional conditional;
    std::vector<bool> write;
  };
  std::deque<Smoothing> smoothing_;
  int SmoothingWindows() const;
  std::vector<Eigen::Quaterniond> q_il_;  ///< extrinsics (constant blocks)
  std::vector<Eigen::Vector3d> t_il_;
  double imu_time_offset_ = 0.0;
  /// Tilt of the gravity from the world's -z (rad, about x and y; see factor::TiltedGravity).
  Eigen::Vector2d gravity_tilt_ = Eigen::Vector2d::Zero();
  std::unique_ptr<lidar::LocalMap> map_;
  std::unique_ptr<ceres::Manifold> so3_;
  int64_t next_output_ns_ = 0;
  int64_t final_ns_ = 0;
  Timing timing_;
  int64_t dropped_imu_ = 0, dropped_scans_ = 0;
  // Health (CheckHealth).
  std::optional<Divergence> divergence_;
  std::optional<State> healthy_;
  bool have_extero_ = false;        ///< a LiDAR scan or an image has been accepted
  int64_t last_extero_ns_ = 0;      ///< end of the last window with LiDAR points or visual factors
  double bad_association_s_ = 0.0;  ///< windows in a row with too few associations (s)
  double usual_association_ = -1.0;  ///< the associated fraction of the windows before (~1 s average; < 0: none yet)
  int failed_solves_ = 0;           ///< windows in a row whose solve failed
  std::vector<int64_t> lidar_silent_since_;  ///< per LiDAR: start of its silence (-1: delivering)
  int64_t camera_silent_since_ = -1;
  std::vector<NewKeyscan> new_keyscans_;
  std::vector<Eigen::Vector3d> last_scan_w_;
  int64_t last_scan_end_ns_ = 0;
  // camera
  std::shared_ptr<const visual::CameraModel> camera_;
  std::unique_ptr<visual::FeatureTracker> tracker_;
  std::unique_ptr<visual::KeyframeWindow> keyframes_;
  std::unique_ptr<ceres::LossFunction> visual_loss_;  ///< of every reprojection factor (null: none)
  Eigen::Quaterniond q_ic_ = Eigen::Quaterniond::Identity();
  Eigen::Vector3d t_ic_ = Eigen::Vector3d::Zero();
  double camera_time_offset_ = 0.0;
  std::deque<Frame> frames_;          ///< tracked, not yet in a window
  /// Landmarks kept past their anchor keyframe (visual.persistent_min_depth): the anchor's camera
  /// pose held, the inverse distance a state (in the prior between windows).
  struct PersistentLandmark {
    Eigen::Isometry3d T_w_ca;
    Eigen::Vector3d bearing;
    double rho = 0.0;
    int64_t anchor_ns = 0;
    bool lost = false;  ///< not tracked any more (or an outlier): marginalized with the window
  };
  std::map<uint64_t, PersistentLandmark> persistent_;  ///< node-stable: rho's address is a block
  std::deque<ImuSample> recent_gyro_;  ///< the last second of IMU samples (feature prediction)
  int64_t last_image_ns_ = std::numeric_limits<int64_t>::min();  ///< stamp of the newest image
  visual::TrackedFrame last_tracked_;
  // The coarse camera time alignment (estimator.opt_time_offset): the rays tracked between
  // consecutive images until it is done, and when it was last tried.
  static constexpr double kRayPairSpanS = 4.0;  ///< the rays of the last this many seconds
  std::deque<visual::RayPair> ray_pairs_;
  std::optional<Frame> ray_prev_;
  bool camera_time_aligned_ = false;
  int64_t hold_offsets_until_ns_ = std::numeric_limits<int64_t>::min();  ///< HoldTimeOffsetsUntil
  std::optional<double> camera_minus_imu_;  ///< t_C - t_I found by the alignment while t_C follows t_I
  std::deque<double> recent_imu_offsets_;   ///< t_I after each of the last second's windows that estimated it
  std::deque<double> recent_camera_offsets_;  ///< t_C likewise, since it stopped following t_I
  int64_t camera_time_align_tried_ns_ = std::numeric_limits<int64_t>::min();
  int64_t dropped_images_ = 0;
  bool record_frames_ = false;                     ///< RecordTrackedFrames
  std::vector<visual::TrackedFrame> recorded_frames_;
  // Loop closure (loop.enable; loop_update.cpp).
  struct LoopJob;
  std::vector<loop::Keyscan> keyscans_;
  double path_m_ = 0.0;
  std::unique_ptr<LoopJob> loop_job_;
  std::optional<int64_t> loop_tried_ns_;  ///< when a candidate was last verified
  int64_t first_output_ns_ = -1;
  /// Records a keyscan for loop detection.
  void AddLoopKeyscan(int64_t t_ns, const Eigen::Isometry3d& T_w_i, const std::vector<Eigen::Vector3d>& points_w);
  /// After each window: applies a finished correction, or starts the verification of a candidate.
  void UpdateLoop(int64_t now_ns);
  void ApplyLoop(const loop::LoopCorrection& c, int64_t now_ns);
  // The front-end thread (camera.frontend_thread). The main thread queues (image, predicted
  // rotation) jobs and takes the tracked frames in order; track_queued_ (main thread only) holds
  // the stamps queued and not yet taken.
  struct TrackJob {
    Image image;
    std::optional<Eigen::Quaterniond> R_prev_cur;
  };
  std::thread tracker_thread_;
  std::mutex track_mu_;
  std::condition_variable track_cv_;
  std::deque<TrackJob> track_jobs_;              ///< guarded by track_mu_
  struct TrackResult {
    visual::TrackedFrame frame;
    std::string key, error;  ///< a dropped image: why (logged once per key by the main thread)
  };
  std::deque<TrackResult> track_done_;           ///< guarded by track_mu_
  std::optional<Eigen::Quaterniond> carried_rotation_;  ///< tracker thread only: of a dropped image
  double track_seconds_ = 0.0;                   ///< tracking time not yet in timing_ (track_mu_)
  bool track_stop_ = false;                      ///< guarded by track_mu_
  std::deque<int64_t> track_queued_;
};

}  // namespace clic::estimator
