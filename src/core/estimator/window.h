#pragma once
// Internal: the factors of one window (see Estimator, VisualBackEnd).
#include <ceres/cost_function.h>
#include <ceres/loss_function.h>

#include <string>
#include <memory>
#include <vector>

#include "clic/estimator/estimator.h"
#include "clic/factor/imu_factor.h"
#include "clic/lidar/degeneracy.h"

namespace clic::estimator {

struct Window {
  int64_t index = 0;
  int64_t begin_ns = 0, end_ns = 0;
  int64_t first_knot = 0, last_knot = 0;  ///< active control points (inclusive)
  std::vector<std::pair<int, LidarPoint>> points;  ///< (LiDAR, point) in [begin, end)
  std::vector<ImuSample> imu;                      ///< samples in [begin, end)
  /// A residual block as added to the problem; costs are owned by the window.
  struct Residual {
    const ceres::CostFunction* cost;
    const ceres::LossFunction* loss;
    std::vector<double*> blocks;
  };
  std::vector<std::unique_ptr<ceres::CostFunction>> owned;
  std::vector<Residual> fixed;  ///< IMU, bias, anchors and the prior: the same in every round
  size_t num_imu_factors = 0;   ///< the first of `fixed` are the IMU samples' factors
  factor::ImuNoise imu_noise;   ///< the sigmas they were made with
  std::vector<Residual> lidar;  ///< point-to-plane, rebuilt by each association
  std::vector<std::unique_ptr<ceres::CostFunction>> lidar_owned;
  /// Reprojection factors and what they observe; not marginalized with the LI window: their
  /// landmarks stay in the keyframe window (or leave it, and then their factors must not be read).
  struct VisualObs {
    uint64_t id = 0;        ///< landmark
    int64_t frame_ns = 0;   ///< frame of the observation
    int64_t anchor_ns = 0;  ///< anchor frame when the factor was made
  };
  std::vector<Residual> visual;
  std::vector<VisualObs> visual_obs;
  std::vector<std::unique_ptr<ceres::CostFunction>> visual_owned;
  std::vector<Residual> depth;      ///< LiDAR depth priors on inverse distances (costs in visual_owned)
  std::vector<double*> rho_blocks;  ///< inverse distances in the problem
  /// Observations of persistent landmarks by this window's frames, their factors (costs owned
  /// here) and which landmark each observes.
  struct PersistentObs {
    uint64_t id = 0;
    int64_t frame_ns = 0;
    Eigen::Vector2d uv;
  };
  std::vector<PersistentObs> persistent_obs;
  std::vector<Residual> persistent;
  std::vector<PersistentObs> persistent_factor_obs;  ///< what each of `persistent` observes
  std::vector<int64_t> constant_knots;  ///< knots of visual factors outside [first_knot, last_knot]
  int keyframes_to_marginalize = 0;     ///< oldest keyframes that leave after the solve
  int solver_iterations = 0;
  bool solver_failed = false;  ///< a solve ended in FAILURE or with an unusable solution
  std::string solver_message;  ///< Ceres' account of it
  int64_t num_associated = 0;  ///< points with a plane in the last association
  int64_t num_in_free_space = 0;  ///< of the others: in the newest views' free space (moving objects)
  lidar::Localizability localizability;  ///< what those points' planes say about the pose
  /// Whether the time offsets are states in this window: after their delay (EstimatesTimeOffset)
  /// and with motion enough to tell them (TimeOffsetInformation).
  bool estimates_offsets = false;
  /// t_I and t_C when the window was made: each moves at most time_offset_max_step_s from there.
  double imu_time_offset_start = 0.0, camera_time_offset_start = 0.0;
};

}  // namespace clic::estimator
