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
#include "clic/common/option_table.h"
#include "clic/visual/camera_model.h"

namespace clic::visual {

/// Config section tracker. min_new_features: detection is the costliest step; a few missing
/// features are topped up a few images later. max_gap_s: after a longer gap between images (a
/// camera dropout) nothing is tracked across it, every feature starts anew.
#define CLIC_TRACKER_OPTIONS(X)                                                                        \
  X(opt, int, max_features, 150, "", x >= 8, "features kept per image ...")                            \
  X(opt, double, min_distance, 25.0, "px", x >= 0, "... at least this far apart")                      \
  X(opt, int, min_new_features, 15, "", x >= 0, "new corners are searched for only when at least this many are missing") \
  X(opt, double, quality, 0.01, "", x > 0 && x < 1, "Shi-Tomasi quality level, relative to the best corner") \
  X(opt, int, block_size, 3, "px", x >= 3, "Shi-Tomasi block size")                                    \
  X(opt, bool, detect_half_resolution, true, "", true, "detect on the image downsampled by 2, refined to sub-pixel on the full one") \
  X(opt, int, pyramid_levels, 3, "", x >= 0, "KLT pyramid levels")                                     \
  X(opt, int, window, 15, "px", x >= 5, "KLT window")                                                  \
  X(opt, double, max_fb_error, 0.5, "px", x > 0, "KLT forward-backward error limit")                  \
  X(opt, double, ransac_threshold, 1.0, "px", x > 0, "RANSAC: a ray's distance from its epipolar plane, in pixels at the image centre") \
  X(opt, bool, equalize, true, "", true, "CLAHE histogram equalization before tracking")               \
  X(opt, double, border, 5.0, "px", x >= 0, "features closer than this to the border are dropped")    \
  X(opt, double, max_gap_s, 0.5, "s", x > 0, "nothing is tracked across a longer gap between images")

struct TrackerOptions {
  CLIC_TRACKER_OPTIONS(CLIC_OPTION_MEMBER)
  CLIC_OPTION_VISITOR(CLIC_TRACKER_OPTIONS)
  /// Pixels farther than this from the principal point are outside the image (fisheye lenses;
  /// 0: none): camera.mask_radius.
  double mask_radius = 0.0;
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
