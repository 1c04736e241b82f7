#include "clic/estimator/lidar_buffer.h"

#include <limits>

namespace clic::estimator {

LidarBuffer::LidarBuffer(size_t num_lidars)
    : points_(num_lidars), end_ns_(num_lidars, std::numeric_limits<int64_t>::min()) {}

bool LidarBuffer::Accept(int lidar, int64_t end_ns) {
  int64_t& last = end_ns_[static_cast<size_t>(lidar)];
  if (end_ns <= last) return false;
  last = end_ns;
  return true;
}

void LidarBuffer::Add(int lidar, const std::vector<LidarPoint>& points) {
  std::deque<LidarPoint>& buffer = points_[static_cast<size_t>(lidar)];
  buffer.insert(buffer.end(), points.begin(), points.end());
}

void LidarBuffer::Take(int64_t begin_ns, int64_t end_ns, std::vector<std::pair<int, LidarPoint>>* out) {
  for (size_t i = 0; i < points_.size(); ++i) {
    std::deque<LidarPoint>& buffer = points_[i];
    while (!buffer.empty() && buffer.front().t_ns < end_ns) {
      if (buffer.front().t_ns >= begin_ns) out->emplace_back(static_cast<int>(i), buffer.front());
      buffer.pop_front();
    }
  }
}

void LidarBuffer::DropBefore(int64_t t_ns) {
  for (std::deque<LidarPoint>& buffer : points_) {
    while (!buffer.empty() && buffer.front().t_ns < t_ns) buffer.pop_front();
  }
}

}  // namespace clic::estimator
