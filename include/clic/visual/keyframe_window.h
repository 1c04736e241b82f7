#pragma once
/// The visual keyframe sliding window (paper Sec. V-B2): frames with their tracked features and
/// the landmarks they observe, of constant size. The newest frame is always in the window; when a
/// frame becomes the second newest it is classified: a keyframe if its rotation-compensated
/// parallax to the last keyframe reaches a threshold or it shares too few features with it. When
/// the window is over size, the oldest frame is marginalized if the second newest is a keyframe,
/// otherwise the second newest is dropped.
///
/// A landmark's anchor is its oldest observation in the window; its inverse distance rho is along
/// that observation's unit bearing. Removing the anchor frame transfers the anchor to the next
/// observation (the caller computes the new rho from the poses). Pure bookkeeping: no poses, no
/// Ceres, no OpenCV.
#include <Eigen/Geometry>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <optional>
#include <vector>

#include "clic/common/option_table.h"

namespace clic::visual {

/// Config section visual (the keyframe window's part). Parallax is measured on a virtual focal
/// length of 460 px, rotation-compensated.
#define CLIC_KEYFRAME_OPTIONS(X)                                                                       \
  X(opt, int, window_size, 10, "frames", x >= 3, "keyframes in the window, the newest included (paper: 10)") \
  X(opt, double, min_parallax_px, 10.0, "px", x >= 0, "a frame is a keyframe if its mean parallax to the last keyframe is at least this ...") \
  X(opt, int, min_tracked, 30, "", x >= 0, "... or it shares fewer features with it")

struct KeyframeOptions {
  CLIC_KEYFRAME_OPTIONS(CLIC_OPTION_MEMBER)
  CLIC_OPTION_VISITOR(CLIC_KEYFRAME_OPTIONS)
};

struct Observation {
  int64_t frame_ns = 0;       ///< the frame's stamp
  Eigen::Vector2d uv;         ///< pixel as measured
  Eigen::Vector3d bearing;    ///< unit ray in the camera frame
};

struct Landmark {
  uint64_t id = 0;
  std::vector<Observation> obs;  ///< one per frame, oldest first; obs.front() is the anchor
  bool triangulated = false;
  double rho = 0.0;              ///< inverse distance along obs.front().bearing (1/m) once triangulated
  /// The inverse distance the LiDAR map gives along the same ray and its sigma (0: none); it
  /// belongs to the anchor ray and goes when the anchor does.
  double rho_lidar = 0.0, rho_lidar_sigma = 0.0;
};

struct WindowFrame {
  int64_t t_ns = 0;
  bool keyframe = false;
  bool classified = false;            ///< keyframe decided (frames become second newest once)
  Eigen::Quaterniond q_w_c = Eigen::Quaterniond::Identity();  ///< orientation when added (for parallax)
  std::vector<uint64_t> ids;          ///< landmarks observed
};

class KeyframeWindow {
 public:
  enum class Slide { kNone, kDropSecondNewest, kMarginalizeOldest };
  /// Computes the new inverse distance of a triangulated landmark whose anchor moves from
  /// obs[0] to obs[1]; nullopt drops the landmark.
  using TransferFn = std::function<std::optional<double>(const Landmark&)>;

  explicit KeyframeWindow(const KeyframeOptions& options) : o_(options) {}

  /// Adds the newest frame (stamps strictly increasing) with its features (id, pixel, bearing)
  /// and orientation; classifies the previous newest. Returns the slide the caller must perform
  /// next (after marginalizing the oldest frame's landmarks for kMarginalizeOldest).
  Slide Add(int64_t t_ns, const Eigen::Quaterniond& q_w_c, const std::vector<uint64_t>& ids,
            const std::vector<Eigen::Vector2d>& uv, const std::vector<Eigen::Vector3d>& bearings);
  /// Removes the oldest frame: its anchored landmarks move to their next observation (transfer)
  /// or are deleted when fewer than 2 observations remain (or transfer says so).
  void RemoveOldest(const TransferFn& transfer);
  /// Removes the second newest frame and its observations (anchors transferred as above).
  void DropSecondNewest(const TransferFn& transfer);
  /// Deletes one observation (an outlier); the landmark goes if it was its anchor or none is left.
  void RemoveObservation(uint64_t id, int64_t frame_ns);
  void RemoveLandmark(uint64_t id) { landmarks_.erase(id); }
  /// Whether landmark id still exists, anchored in frame anchor_ns and observed in frame_ns.
  bool Has(uint64_t id, int64_t frame_ns, int64_t anchor_ns) const;

  const std::deque<WindowFrame>& Frames() const { return frames_; }
  std::map<uint64_t, Landmark>& Landmarks() { return landmarks_; }
  const std::map<uint64_t, Landmark>& Landmarks() const { return landmarks_; }
  /// Triangulated landmarks anchored in the oldest frame (those marginalized with it).
  std::vector<uint64_t> AnchoredInOldest() const;
  int Size() const { return static_cast<int>(frames_.size()); }
  /// Mean parallax (px, virtual focal 460) and number of shared features between two frames.
  std::pair<double, int> Parallax(const WindowFrame& a, const WindowFrame& b) const;
  /// Counters since the start.
  int64_t KeyframesMarginalized() const { return marginalized_; }
  int64_t FramesDropped() const { return dropped_; }

 private:
  void RemoveFrame(size_t index, const TransferFn& transfer);
  const Observation* Find(const Landmark& l, int64_t frame_ns) const;

  KeyframeOptions o_;
  std::deque<WindowFrame> frames_;
  std::map<uint64_t, Landmark> landmarks_;
  int64_t marginalized_ = 0, dropped_ = 0;
};

}  // namespace clic::visual
