#include "clic/estimator/imu_initializer.h"

#include <sstream>

#include <cmath>

namespace clic::estimator {
namespace {

/// Per-axis mean and standard deviation of the vectors added.
struct Moments {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero(), sq = Eigen::Vector3d::Zero();
  int n = 0;
  void Add(const Eigen::Vector3d& v) {
    sum += v;
    sq += v.cwiseProduct(v);
    ++n;
  }
  Eigen::Vector3d Mean() const { return sum / n; }
  Eigen::Vector3d Std() const { return (sq / n - Mean().cwiseProduct(Mean())).cwiseMax(0.0).cwiseSqrt(); }
};

/// Mean and per-axis standard deviation.
void Stats(const std::deque<ImuSample>& w, bool gyro, Eigen::Vector3d* mean, Eigen::Vector3d* stddev) {
  Moments m;
  for (const ImuSample& x : w) m.Add(gyro ? x.gyro : x.accel);
  *mean = m.Mean();
  *stddev = m.Std();
}

/// Per-axis standard deviation of the means of consecutive blocks of block_ns (from the first
/// sample; the last, partial block left out unless it is the only one); block_ns 0: of the samples.
Eigen::Vector3d BlockSpread(const std::deque<ImuSample>& w, bool gyro, int64_t block_ns) {
  if (block_ns <= 0) {
    Eigen::Vector3d mean, stddev;
    Stats(w, gyro, &mean, &stddev);
    return stddev;
  }
  Moments blocks, block;
  int64_t block_end = w.front().t_ns + block_ns;
  for (const ImuSample& x : w) {
    if (x.t_ns >= block_end && block.n > 0) {
      blocks.Add(block.Mean());
      block = Moments();
      while (block_end <= x.t_ns) block_end += block_ns;
    }
    block.Add(gyro ? x.gyro : x.accel);
  }
  if (blocks.n == 0 && block.n > 0) blocks.Add(block.Mean());
  return blocks.Std();
}

}  // namespace

ImuInitializer::ImuInitializer(const InitializerOptions& options, Logger logger) : o_(options), log_(std::move(logger)) {}

std::optional<InitialState> ImuInitializer::Add(const ImuSample& s) {
  if (!window_.empty() && s.t_ns <= window_.back().t_ns) return std::nullopt;  // out of order: ignore
  window_.push_back(s);
  if (samples_++ == 0) first_ns_ = s.t_ns;
  last_ns_ = s.t_ns;
  const int64_t span = static_cast<int64_t>(o_.window_s * 1e9);
  if (window_.back().t_ns - window_.front().t_ns < span) return std::nullopt;
  Eigen::Vector3d gyro_mean, gyro_std, acc_mean, acc_std;
  Stats(window_, true, &gyro_mean, &gyro_std);
  Stats(window_, false, &acc_mean, &acc_std);
  const int64_t block_ns = static_cast<int64_t>(o_.block_s * 1e9);
  const Eigen::Vector3d gyro_spread = BlockSpread(window_, true, block_ns), acc_spread = BlockSpread(window_, false, block_ns);
  const bool still = gyro_spread.maxCoeff() < o_.max_gyro_std && acc_spread.maxCoeff() < o_.max_accel_std &&
                     gyro_mean.cwiseAbs().maxCoeff() < o_.max_gyro_mean &&
                     std::abs(acc_mean.norm() - o_.gravity) < o_.max_gravity_error;
  if (!still) {
    std::ostringstream why;
    why << "gyro std " << gyro_spread.maxCoeff() << " rad/s (limit " << o_.max_gyro_std << "), mean rate "
        << gyro_mean.cwiseAbs().maxCoeff() << " rad/s (limit " << o_.max_gyro_mean << "), accel std " << acc_spread.maxCoeff()
        << " m/s^2 (limit " << o_.max_accel_std << "), |f| " << acc_mean.norm() << " m/s^2 (gravity " << o_.gravity
        << " +- " << o_.max_gravity_error << "); the deviations are of " << o_.block_s << " s means";
    last_rejection_ = why.str();
    if (rejections_++ == 0 || rejections_ % 20 == 0) {
      log_.Warn("IMU initialization: the sensor is not static (gyro std ", gyro_spread.maxCoeff(), " rad/s, mean rate ",
                gyro_mean.cwiseAbs().maxCoeff(), " rad/s, accel std ", acc_spread.maxCoeff(), " m/s^2, |f| ",
                acc_mean.norm(), " m/s^2); waiting for a static period of ", o_.window_s, " s");
    }
    while (!window_.empty() && window_.back().t_ns - window_.front().t_ns > span / 2) window_.pop_front();
    return std::nullopt;
  }
  InitialState init;
  init.t_ns = window_.back().t_ns;
  // At rest f = R^T (0, 0, g): the rotation that takes the mean specific force to +z (yaw 0).
  init.q_w_i = Eigen::Quaterniond::FromTwoVectors(acc_mean, Eigen::Vector3d::UnitZ());
  init.gyro_bias = gyro_mean;
  init.gyro_std = gyro_std;
  init.accel_std = acc_std;
  init.accel_mean = acc_mean;
  init.samples = static_cast<int>(window_.size());
  init.accel_bias = (acc_mean.norm() - o_.gravity) * acc_mean.normalized();
  log_.Info("IMU initialized from ", window_.size(), " static samples: gravity ", acc_mean.norm(), " m/s^2, gyro bias [",
            gyro_mean.transpose(), "] rad/s");
  return init;
}

std::string ImuInitializer::Status() const {
  std::ostringstream out;
  if (samples_ == 0) return "no IMU sample arrived";
  const double span_s = (last_ns_ - first_ns_) * 1e-9;
  if (rejections_ == 0) {
    out << "the IMU samples span " << span_s << " s; the static initialization needs " << o_.window_s
        << " s of a still sensor (init.window_s)";
  } else {
    out << "the sensor was never static for " << o_.window_s << " s in " << span_s << " s of IMU (" << samples_
        << " samples); the last window: " << last_rejection_ << " (init.* options)";
  }
  return out.str();
}

}  // namespace clic::estimator
