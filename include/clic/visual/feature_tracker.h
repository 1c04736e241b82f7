#pragma once
/// The visual front end (paper Sec. V-B1): Shi-Tomasi corners tracked by pyramidal KLT with a
/// forward-backward check and an essential-matrix RANSAC on the unit bearings, a minimum distance between features,
/// optional histogram equalization and an image mask; the IMU's rotation between frames, when
/// given, predicts where the features move (fast hand-held rotations). OpenCV stays in the .cpp.
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "clic/common/types.h"
#include "clic/visual/camera_model.h"

namespace clic::visual {

struct TrackerOptions {
  /// Features kept per image, and the minimum distance between them (px).
  int max_features = 150;
  double min_distance = 25.0;
  /// New corners are searched for only when at least this many are missing (detection is the
  /// costliest step; a few missing features are topped up a few images later).
  int min_new_features = 15;
  /// Shi-Tomasi quality level (relative to the best corner) and block size.
  double quality = 0.01;
  int block_size = 3;
  /// Detect on the image downsampled by 2 (4x fewer pixels), refined to sub-pixel on the full one.
  bool detect_half_resolution = true;
  /// KLT: pyramid levels, window (px), forward-backward error limit (px).
  int pyramid_levels = 3;
  int window = 15;
  double max_fb_error = 0.5;
  /// RANSAC threshold of the essential matrix: distance of a ray from its epipolar plane, in
  /// pixels at the image centre (px).
  double ransac_threshold = 1.0;
  /// CLAHE histogram equalization before tracking.
  bool equalize = true;
  /// Pixels farther than this from the principal point are outside the image (fisheye lenses; 0: none).
  double mask_radius = 0.0;
  /// Features closer than this to the border are dropped (px).
  double border = 5.0;
  /// After a gap longer than this between images (s; a camera dropout) nothing is tracked across
  /// it: every feature starts anew.
  double max_gap_s = 0.5;
};

struct Feature {
  uint64_t id = 0;
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();  ///< pixel (distorted, as measured)
  int track_length = 1;                           ///< frames tracked so far, this one included
};

struct TrackedFrame {
  int64_t t_ns = 0;
  std::vector<Feature> features;
};

struct TrackerStats {
  int tracked = 0;          ///< features carried over from the previous image
  int lost_klt = 0;         ///< lost by KLT or the forward-backward check
  int rejected_ransac = 0;  ///< outliers of the fundamental matrix
  int detected = 0;         ///< new corners
};

class FeatureTracker {
 public:
  FeatureTracker(const TrackerOptions& options, std::shared_ptr<const CameraModel> camera);
  ~FeatureTracker();
  /// Tracks the previous image's features into `image` and tops them up with new corners.
  /// R_prev_cur (optional): rotation of this camera frame in the previous one (from the gyro).
  TrackedFrame Track(const Image& image, const std::optional<Eigen::Quaterniond>& R_prev_cur = std::nullopt);
  const TrackerStats& LastStats() const { return stats_; }

 private:
  struct Impl;  // OpenCV state
  std::unique_ptr<Impl> impl_;
  TrackerStats stats_;
};

}  // namespace clic::visual
