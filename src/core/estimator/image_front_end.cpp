#include "clic/estimator/image_front_end.h"

#include <chrono>

#include "clic/common/time.h"
#include "clic/visual/image_codec.h"

namespace clic::estimator {

ImageFrontEnd::ImageFrontEnd(const visual::TrackerOptions& options, std::shared_ptr<const visual::CameraModel> camera)
    : camera_(camera), tracker_(std::make_unique<visual::FeatureTracker>(options, std::move(camera))) {}

ImageFrontEnd::~ImageFrontEnd() { Stop(); }

void ImageFrontEnd::Stop() {
  if (!thread_.joinable()) return;
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

bool ImageFrontEnd::SizeFits(const Image& image, std::string* error) const {
  if (image.width == camera_->Width() && image.height == camera_->Height() &&
      image.data.size() == static_cast<size_t>(image.width) * static_cast<size_t>(image.height)) {
    return true;
  }
  *error = "an image of " + std::to_string(image.width) + "x" + std::to_string(image.height) +
           " but camera.width/height say " + std::to_string(camera_->Width()) + "x" +
           std::to_string(camera_->Height()) + ": images of another size are dropped";
  return false;
}

bool ImageFrontEnd::DecodeAndCheck(Image* image, std::string* key, std::string* error) const {
  if (!visual::DecodeImage(image, error)) {
    *key = "image-decode";
    *error += ": such images are dropped";
    return false;
  }
  if (!SizeFits(*image, error)) {
    *key = "image-size";
    return false;
  }
  return true;
}

bool ImageFrontEnd::Queue(Image image, const std::optional<Eigen::Quaterniond>& R_prev_cur) {
  const bool started = !thread_.joinable();
  if (started) thread_ = std::thread([this] { Loop(); });
  queued_.push_back(image.t_ns);
  {
    std::lock_guard<std::mutex> lock(mu_);
    jobs_.push_back({std::move(image), R_prev_cur});
  }
  cv_.notify_all();
  return started;
}

void ImageFrontEnd::Loop() {
  std::unique_lock<std::mutex> lock(mu_);
  while (true) {
    cv_.wait(lock, [this] { return stop_ || !jobs_.empty(); });
    if (stop_) return;
    Job job = std::move(jobs_.front());
    jobs_.pop_front();
    lock.unlock();
    const auto t = std::chrono::steady_clock::now();
    Result result;
    result.frame.t_ns = job.image.t_ns;
    if (DecodeAndCheck(&job.image, &result.key, &result.error)) {
      // After a dropped image, the predicted rotation runs from the last image tracked.
      std::optional<Eigen::Quaterniond> R = job.R_prev_cur;
      if (R && carried_rotation_) R = (*carried_rotation_ * *R).normalized();
      carried_rotation_.reset();
      result.frame = tracker_->Track(job.image, R);
    } else {
      carried_rotation_ = job.R_prev_cur;
    }
    const double seconds = SecondsSince(t);
    lock.lock();
    done_.push_back(std::move(result));
    seconds_ += seconds;
    cv_.notify_all();
  }
}

double ImageFrontEnd::Await(const std::function<bool(int64_t stamp_ns)>& wait_for,
                            const std::function<void(Result&&)>& take) {
  if (!thread_.joinable()) return 0.0;
  double seconds = 0.0;
  std::unique_lock<std::mutex> lock(mu_);
  while (true) {
    while (!done_.empty()) {  // in queue order
      take(std::move(done_.front()));
      done_.pop_front();
      queued_.pop_front();
    }
    seconds += seconds_;
    seconds_ = 0.0;
    if (queued_.empty() || !wait_for(queued_.front())) return seconds;
    cv_.wait(lock, [this] { return !done_.empty(); });
  }
}

const ImageFrontEnd::Frame& ImageFrontEnd::Accept(visual::TrackedFrame tracked) {
  if (record_) recorded_.push_back(tracked);
  last_tracked_ = std::move(tracked);
  Frame f;
  f.t_ns = last_tracked_.t_ns;
  for (const visual::Feature& feature : last_tracked_.features) {
    Eigen::Vector3d bearing;
    if (!camera_->Lift(feature.uv, &bearing)) continue;
    f.ids.push_back(feature.id);
    f.uv.push_back(feature.uv);
    f.bearings.push_back(bearing);
  }
  frames_.push_back(std::move(f));
  while (frames_.size() > 400) frames_.pop_front();  // bounded before the initialization
  return frames_.back();
}

void ImageFrontEnd::Record(bool on) {
  record_ = on;
  if (!on) std::vector<visual::TrackedFrame>().swap(recorded_);
}

std::vector<visual::TrackedFrame> ImageFrontEnd::TakeRecorded() {
  std::vector<visual::TrackedFrame> out;
  out.swap(recorded_);
  return out;
}

std::unique_ptr<visual::FeatureTracker> ImageFrontEnd::Release() {
  Stop();
  return std::move(tracker_);
}

void ImageFrontEnd::AddImu(const ImuSample& s, double keep_s) {
  recent_imu_.push_back(s);
  while (recent_imu_.front().t_ns < s.t_ns - SecToNs(keep_s)) recent_imu_.pop_front();
}

}  // namespace clic::estimator
