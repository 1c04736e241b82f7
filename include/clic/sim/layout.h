#pragma once
/// The simulated datasets' layouts: what the real bags of NTU VIRAL, Newer College and the LVI-SAM
/// dataset carry (topics, message types, frame ids, rates, stamp conventions, published extrinsics,
/// intrinsics and IMU axes; ../shared/DATASETS.md).
#include <optional>
#include <string>
#include <vector>

#include "clic/sim/sensors.h"

namespace clic::sim {

/// A position-only ground-truth tracker (NTU VIRAL's Leica prism), published in the bag.
struct PrismSpec {
  std::string topic;
  std::string frame_id;
  double rate_hz = 20.0;
  Eigen::Vector3d lever_arm = Eigen::Vector3d::Zero();  ///< prism in the IMU frame
};

struct DatasetLayout {
  std::string name;
  ImuSpec imu;
  std::vector<LidarSpec> lidars;
  CameraSpec camera;
  std::optional<PrismSpec> prism;
  /// The IMU in the platform frame (x forward, y left, z up): T_w_imu = T_w_platform * this.
  Eigen::Isometry3d T_platform_imu = Eigen::Isometry3d::Identity();
};

/// "viral", "ncd" or "lvi"; returns false for another name.
bool MakeLayout(const std::string& name, DatasetLayout* layout);

}  // namespace clic::sim
