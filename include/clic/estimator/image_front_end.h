#pragma once
/// The camera's front end in the estimator: checks each image (decoding a compressed one), tracks
/// its features (visual::FeatureTracker, with the rotation the gyro predicts) in line or, with
/// camera.frontend_thread, on a thread of its own that hands the results back in arrival order,
/// and holds the tracked frames, their features lifted to bearings, until their window takes them.
#include <condition_variable>
#include <deque>
#include <algorithm>
#include <functional>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <Eigen/Geometry>

#include "clic/common/types.h"
#include "clic/visual/feature_tracker.h"

namespace clic::estimator {

class ImageFrontEnd {
 public:
  /// A tracked image, or why it was dropped (error not empty; key: its once-per-cause log key).
  struct Result {
    visual::TrackedFrame frame;
    std::string key, error;
  };

  /// A tracked image's features that the camera model could lift, waiting for its window.
  struct Frame {
    int64_t t_ns;  ///< stamp (camera clock)
    std::vector<uint64_t> ids;
    std::vector<Eigen::Vector2d> uv;
    std::vector<Eigen::Vector3d> bearings;
  };

  ImageFrontEnd(const visual::TrackerOptions& options, std::shared_ptr<const visual::CameraModel> camera);
  /// Stops the thread (the images it has not tracked are dropped).
  ~ImageFrontEnd();

  /// Whether a decoded image has the camera's size (error: why not).
  bool SizeFits(const Image& image, std::string* error) const;
  /// Decodes a compressed image and checks its size; false with a log key and the reason if it
  /// must be dropped. Either thread.
  bool DecodeAndCheck(Image* image, std::string* key, std::string* error) const;

  /// In line: the features of an accepted image.
  visual::TrackedFrame Track(const Image& image, const std::optional<Eigen::Quaterniond>& R_prev_cur) {
    return tracker_->Track(image, R_prev_cur);
  }
  /// On the thread (started by the first call; returns true then): the image is decoded, checked
  /// and tracked there.
  bool Queue(Image image, const std::optional<Eigen::Quaterniond>& R_prev_cur);
  /// Hands the thread's results over in queue order to `take`, then waits for more while the
  /// oldest image not yet handed over is one `wait_for(stamp)` asks for. Returns the thread's
  /// tracking time (s) since the last call. Nothing without a thread.
  double Await(const std::function<bool(int64_t stamp_ns)>& wait_for, const std::function<void(Result&&)>& take);
  bool Threaded() const { return thread_.joinable(); }

  /// The tracker, with its last image and feature ids, for an estimator that goes on from here
  /// (after every queued image was handed over): the thread stops.
  std::unique_ptr<visual::FeatureTracker> Release();
  void Adopt(std::unique_ptr<visual::FeatureTracker> tracker) { tracker_ = std::move(tracker); }

  /// A tracked image accepted: kept as the last one (and recorded), its frame queued for its
  /// window (at most 400 are kept before the initialization); returns that frame.
  const Frame& Accept(visual::TrackedFrame tracked);
  /// The frames waiting for their window, oldest first (a window takes those it covers).
  std::deque<Frame>& Waiting() { return frames_; }
  const visual::TrackedFrame& LastTracked() const { return last_tracked_; }
  /// The tracked frames accepted are kept for TakeRecorded (off: none are, and those kept are dropped).
  void Record(bool on);
  std::vector<visual::TrackedFrame> TakeRecorded();
  /// The IMU samples of the last keep_s seconds before s (with s): the gyro's prediction of the
  /// features' motion, t_C's alignment by rotation.
  void AddImu(const ImuSample& s, double keep_s);
  const std::deque<ImuSample>& RecentImu() const { return recent_imu_; }
  /// The newest image stamp accepted (camera clock; int64 min: none yet): tracked or queued.
  int64_t NewestStamp() const { return newest_ns_; }
  void Accepted(int64_t stamp_ns) { newest_ns_ = std::max(newest_ns_, stamp_ns); }
  /// An image dropped (out of order, another clock, undecodable, another size).
  void CountDropped() { ++dropped_; }
  int64_t Dropped() const { return dropped_; }

 private:
  struct Job {
    Image image;
    std::optional<Eigen::Quaterniond> R_prev_cur;
  };
  /// The thread: tracks the queued images in order.
  void Loop();
  void Stop();

  std::shared_ptr<const visual::CameraModel> camera_;
  std::unique_ptr<visual::FeatureTracker> tracker_;
  std::thread thread_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<Job> jobs_;        ///< guarded by mu_
  std::deque<Result> done_;     ///< guarded by mu_
  double seconds_ = 0.0;        ///< tracking time not yet returned by Await (mu_)
  bool stop_ = false;           ///< guarded by mu_
  std::deque<int64_t> queued_;  ///< caller's thread only: the stamps queued and not yet handed over
  std::optional<Eigen::Quaterniond> carried_rotation_;  ///< the thread only: of a dropped image
  std::deque<Frame> frames_;  ///< tracked, not yet in a window
  visual::TrackedFrame last_tracked_;
  bool record_ = false;
  std::vector<visual::TrackedFrame> recorded_;
  int64_t dropped_ = 0;
  std::deque<ImuSample> recent_imu_;  ///< caller's thread only
  int64_t newest_ns_ = std::numeric_limits<int64_t>::min();
};

}  // namespace clic::estimator
