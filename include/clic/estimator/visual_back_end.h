#pragma once
/// The camera's part of each window (paper Sec. V-B2): the keyframe window and its landmarks (an
/// inverse distance in an anchor keyframe, triangulated from the spline), the far landmarks kept
/// past their anchor (visual.persistent_min_depth), their reprojection factors in the window,
/// their outliers, and the marginalization of the keyframe that leaves.
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <vector>

#include <Eigen/Geometry>

#include <ceres/loss_function.h>

#include "clic/common/log.h"
#include "clic/common/time.h"
#include "clic/estimator/image_front_end.h"
#include "clic/estimator/options.h"
#include "clic/estimator/scan_mapper.h"
#include "clic/estimator/timing.h"
#include "clic/factor/factor_common.h"
#include "clic/factor/marginalization.h"
#include "clic/spline/trajectory.h"
#include "clic/visual/keyframe_window.h"

namespace ceres {
class CostFunction;
class Problem;
}  // namespace ceres

namespace clic::estimator {

struct Window;  // the factors of one window (window.h)

/// The camera's calibration as parameter blocks: the camera's rotation and position in the IMU
/// frame (held) and its time offset t_C (a state with estimator.opt_time_offset).
struct CameraCalibration {
  Eigen::Quaterniond q_ic = Eigen::Quaterniond::Identity();
  Eigen::Vector3d t_ic = Eigen::Vector3d::Zero();
  double time_offset = 0.0;  ///< t_C (s)
  /// A camera stamp's time on the LiDAR clock.
  int64_t ImageTime(int64_t stamp_ns) const { return stamp_ns + SecToNs(time_offset); }
};

class VisualBackEnd {
 public:
  /// The estimator's trajectory, camera calibration, LiDAR map and timing, kept by reference.
  /// estimate_time_offset: estimator.opt_time_offset (then t_C is in the priors).
  VisualBackEnd(const CameraOptions& options, std::shared_ptr<const visual::CameraModel> camera,
                bool estimate_time_offset, std::optional<spline::CubicTrajectory>& trajectory,
                CameraCalibration& calibration, const ScanMapper& mapper, Timing& timing, Logger log);
  ~VisualBackEnd();

  /// Before the solve: the frames exposed before the window's end leave `frames` for the
  /// keyframe window; new landmarks are triangulated and the reprojection factors of the
  /// landmarks and of the persistent ones added to the window.
  void AddToWindow(std::deque<ImageFrontEnd::Frame>* frames, Window* win);
  /// Before every solve: drops the factors that do not evaluate at the current state (the
  /// landmark outside its frame's projectable region: an outlier track), and their observations.
  void DropUnprojectable(Window* win);
  /// After the solve: the observations whose residual is beyond visual.outlier_px and the
  /// landmarks out of the depth range leave; then the keyframes that leave the keyframe window,
  /// their landmarks marginalized into a prior among the window's fixed factors.
  void RemoveOutliersAndSlide(Window* win);

  /// The problem's bounds: the persistent landmarks' inverse distances stay positive.
  void BoundPersistent(ceres::Problem* problem);
  /// The persistent landmarks lost in this window whose inverse distance its factors hold: they
  /// leave the state with the marginalization.
  void AddLostPersistent(const Window& win, std::vector<double*>* drop);
  /// The reprojection factors of the window on the marginalized knots `knots` into the
  /// conditional (their landmarks and the camera's blocks held).
  void HoldInConditional(const Window& win, const std::set<double*>& knots, factor::Marginalizer* m) const;
  /// After the marginalization: the lost persistent landmarks are gone.
  void ForgetLost();
  /// A loop correction moved the trajectory by delta: so do the held anchors of the persistent
  /// landmarks.
  void MoveAnchors(const Eigen::Isometry3d& delta);
  /// The camera's calibration blocks the priors hold: the extrinsic, and t_C unless it is
  /// estimated (then it is in the priors from the start).
  std::vector<double*> BlocksHeldInPriors() const;

  /// World positions of the triangulated landmarks and of the persistent ones.
  std::vector<Eigen::Vector3d> Landmarks() const;

 private:
  /// A landmark kept past its anchor keyframe: the anchor's camera pose held, the inverse
  /// distance a state (in the prior between windows).
  struct PersistentLandmark {
    Eigen::Isometry3d T_w_ca;
    Eigen::Vector3d bearing;
    double rho = 0.0;
    int64_t anchor_ns = 0;
    bool lost = false;  ///< not tracked any more (or an outlier): marginalized with the window
  };
  /// The reprojection residual of a landmark's observation k, in the held-frames form when both
  /// frames lie before the window; knots: the spline knots it touches (none when held).
  struct Residual {
    std::unique_ptr<ceres::CostFunction> cost;
    std::vector<double*> blocks;
    std::vector<int64_t> knots;
  };

  std::optional<Eigen::Isometry3d> CameraPose(int64_t stamp_ns) const;
  /// The pixel noise of an observation made this long after its anchor's (visual.track_drift_px).
  double ObsSigma(int64_t anchor_ns, int64_t frame_ns) const;
  std::optional<double> TransferAnchor(const visual::Landmark& l) const;
  void Triangulate();
  /// visual.lidar_depth_sigma: the prior on a new landmark's inverse distance from the local map.
  void LidarDepth(const Eigen::Isometry3d& T_w_c, const Eigen::Vector3d& bearing, const Eigen::Vector3d& p_w,
                  visual::Landmark* l) const;
  /// The observations' times on the knot grid; false if one is off the spline or none touches an
  /// active control point (first_knot on).
  bool ObservationTimes(const visual::Landmark& l, int64_t first_knot, std::vector<factor::SplineTime>* times) const;
  Residual MakeResidual(visual::Landmark& l, size_t k, const std::vector<factor::SplineTime>& times, int64_t first_knot);
  void AddFactors(Window* win);
  /// visual.persistent_min_depth: a far landmark of the oldest keyframe becomes persistent (true)
  /// instead of being marginalized; the observations of later frames; their outliers and losses.
  bool MakePersistent(uint64_t id, const visual::Landmark& l, int64_t newest_ns);
  void AddPersistentFactors(Window* win);
  void CheckPersistent(Window* win);
  void RemoveOutliers(Window* win);
  void MarginalizeOldestKeyframe(Window* win);

  CameraOptions o_;
  std::shared_ptr<const visual::CameraModel> camera_;
  bool estimate_time_offset_;
  std::optional<spline::CubicTrajectory>& trajectory_;
  CameraCalibration& cal_;
  const ScanMapper& mapper_;
  Timing& timing_;
  Logger log_;
  std::unique_ptr<visual::KeyframeWindow> keyframes_;
  std::unique_ptr<ceres::LossFunction> loss_;  ///< of every reprojection factor (null: none)
  std::map<uint64_t, PersistentLandmark> persistent_;  ///< node-stable: rho's address is a block
};

}  // namespace clic::estimator
