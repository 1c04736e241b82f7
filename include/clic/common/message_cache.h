#pragma once
/// Orders measurements from several sensors by time before they reach the estimator: messages of
/// different topics arrive with transport jitter (and a LiDAR scan only once it is complete), so
/// an item is released only when every active source has reported a later time, by `delay`. A
/// source that fell `stale` behind the newest one (a dropout, a missing sensor) stops holding the
/// others back.
#include <algorithm>
#include <cstdint>
#include <limits>
#include <map>
#include <vector>

namespace clic {

template <typename T>
class MessageCache {
 public:
  MessageCache(int sources, int64_t delay_ns, int64_t stale_ns)
      : latest_(static_cast<size_t>(sources), std::numeric_limits<int64_t>::min()), delay_(delay_ns), stale_(stale_ns) {}

  /// Adds an item of `source` keyed by its time.
  void Push(int source, int64_t t_ns, T item) {
    latest_[static_cast<size_t>(source)] = std::max(latest_[static_cast<size_t>(source)], t_ns);
    items_.emplace(t_ns, std::move(item));
  }

  /// The items every active source has moved past (oldest first).
  std::vector<T> Pop() {
    const int64_t newest = *std::max_element(latest_.begin(), latest_.end());
    int64_t horizon = std::numeric_limits<int64_t>::max();
    for (int64_t t : latest_) {
      if (t == std::numeric_limits<int64_t>::min() || t < newest - stale_) continue;  // silent: ignored
      horizon = std::min(horizon, t);
    }
    std::vector<T> out;
    if (horizon == std::numeric_limits<int64_t>::max()) return out;
    while (!items_.empty() && items_.begin()->first <= horizon - delay_) {
      out.push_back(std::move(items_.begin()->second));
      items_.erase(items_.begin());
    }
    return out;
  }

  /// Every item still held (at the end of the data).
  std::vector<T> Flush() {
    std::vector<T> out;
    for (auto& [t, item] : items_) out.push_back(std::move(item));
    items_.clear();
    return out;
  }

  size_t Size() const { return items_.size(); }

 private:
  std::vector<int64_t> latest_;
  int64_t delay_, stale_;
  std::multimap<int64_t, T> items_;
};

}  // namespace clic
