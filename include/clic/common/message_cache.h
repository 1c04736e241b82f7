#pragma once
/// Orders measurements from several sensors by time before they reach the estimator: messages of
/// different topics arrive with transport jitter (and a LiDAR scan only once it is complete), so
/// an item is released only when every active source has reported a later time, by `delay`. A
/// source that fell `stale` behind the newest one (a dropout, a missing sensor) stops holding the
/// others back. A source whose time goes back by more than `jump` (a bag played in a loop) ends
/// an epoch: what is held is released first, in time order, and the cache starts over, so the
/// items of the new epoch are ordered among themselves and not mixed with the old ones.
#include <algorithm>
#include <cstdint>
#include <limits>
#include <map>
#include <vector>

namespace clic {

template <typename T>
class MessageCache {
 public:
  MessageCache(int sources, int64_t delay_ns, int64_t stale_ns,
               int64_t jump_ns = std::numeric_limits<int64_t>::max())
      : latest_(static_cast<size_t>(sources), kNone), delay_(delay_ns), stale_(stale_ns), jump_(jump_ns) {}

  /// Adds an item of `source` keyed by its time.
  void Push(int source, int64_t t_ns, T item) {
    int64_t& latest = latest_[static_cast<size_t>(source)];
    if (latest != kNone && t_ns < latest && latest - t_ns > jump_) {
      // Time went back: the old epoch's items go out first; the sources start again.
      for (T& held : Flush()) released_.push_back(std::move(held));
      std::fill(latest_.begin(), latest_.end(), kNone);
      ++epochs_;
    }
    latest = std::max(latest, t_ns);
    items_.emplace(t_ns, std::move(item));
  }

  /// The items every active source has moved past (oldest first; after a jump back in time, the
  /// old epoch's first).
  std::vector<T> Pop() {
    std::vector<T> out;
    out.swap(released_);
    const int64_t newest = *std::max_element(latest_.begin(), latest_.end());
    int64_t horizon = std::numeric_limits<int64_t>::max();
    for (int64_t t : latest_) {
      if (t == kNone || t < newest - stale_) continue;  // silent: ignored
      horizon = std::min(horizon, t);
    }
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
    out.swap(released_);
    for (auto& [t, item] : items_) out.push_back(std::move(item));
    items_.clear();
    return out;
  }

  size_t Size() const { return items_.size() + released_.size(); }
  /// How many times time went back (each starts a new epoch).
  int Epochs() const { return epochs_; }

 private:
  static constexpr int64_t kNone = std::numeric_limits<int64_t>::min();
  std::vector<int64_t> latest_;
  int64_t delay_, stale_, jump_;
  std::vector<T> released_;  ///< the old epoch's items, out at the next Pop
  int epochs_ = 0;
  std::multimap<int64_t, T> items_;
};

}  // namespace clic
