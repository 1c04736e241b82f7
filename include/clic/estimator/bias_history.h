#pragma once
/// The IMU biases as parameter blocks, one per window: from the oldest window still solved or in
/// the prior to the newest (each window's bias starts at the previous one's).
#include <cstddef>
#include <cstdint>
#include <deque>

#include <Eigen/Core>

namespace clic::estimator {

struct ImuBias {
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();
};

class BiasHistory {
 public:
  /// Window 0's bias: `first`; no other.
  void Start(const ImuBias& first) {
    biases_.clear();
    biases_.push_back(first);
    first_window_ = 0;
  }
  void Clear() { biases_.clear(); }
  bool Empty() const { return biases_.empty(); }
  /// Window w's bias (w from the oldest kept to the newest); its address is stable until it is
  /// dropped.
  ImuBias& Of(int64_t w) { return biases_[static_cast<size_t>(w - first_window_)]; }
  const ImuBias& Newest() const { return biases_.back(); }
  /// The next window's bias, a copy of the newest.
  void AddNext() { biases_.push_back(biases_.back()); }
  /// The oldest window's bias leaves (marginalized).
  void DropOldest() {
    biases_.pop_front();
    ++first_window_;
  }

 private:
  std::deque<ImuBias> biases_;  ///< node-stable: each is a parameter block
  int64_t first_window_ = 0;    ///< the window of biases_.front()
};

}  // namespace clic::estimator
