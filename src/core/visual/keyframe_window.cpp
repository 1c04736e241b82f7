#include "clic/visual/keyframe_window.h"

#include <algorithm>
#include <cmath>

namespace clic::visual {
namespace {
constexpr double kVirtualFocal = 460.0;
}

const Observation* KeyframeWindow::Find(const Landmark& l, int64_t frame_ns) const {
  for (const Observation& o : l.obs) {
    if (o.frame_ns == frame_ns) return &o;
  }
  return nullptr;
}

bool KeyframeWindow::Has(uint64_t id, int64_t frame_ns, int64_t anchor_ns) const {
  const auto it = landmarks_.find(id);
  if (it == landmarks_.end() || it->second.obs.empty() || it->second.obs.front().frame_ns != anchor_ns) return false;
  return Find(it->second, frame_ns) != nullptr;
}

std::pair<double, int> KeyframeWindow::Parallax(const WindowFrame& a, const WindowFrame& b) const {
  double sum = 0.0;
  int n = 0;
  for (uint64_t id : b.ids) {
    const auto it = landmarks_.find(id);
    if (it == landmarks_.end()) continue;
    const Observation* oa = Find(it->second, a.t_ns);
    const Observation* ob = Find(it->second, b.t_ns);
    if (!oa || !ob) continue;
    const Eigen::Vector3d da = a.q_w_c * oa->bearing, db = b.q_w_c * ob->bearing;
    sum += kVirtualFocal * std::atan2(da.cross(db).norm(), da.dot(db));
    ++n;
  }
  return {n > 0 ? sum / n : 0.0, n};
}

KeyframeWindow::Slide KeyframeWindow::Add(int64_t t_ns, const Eigen::Quaterniond& q_w_c,
                                          const std::vector<uint64_t>& ids, const std::vector<Eigen::Vector2d>& uv,
                                          const std::vector<Eigen::Vector3d>& bearings) {
  if (!frames_.empty() && t_ns <= frames_.back().t_ns) return Slide::kNone;
  WindowFrame f;
  f.t_ns = t_ns;
  f.q_w_c = q_w_c;
  f.ids = ids;
  for (size_t i = 0; i < ids.size(); ++i) {
    Landmark& l = landmarks_[ids[i]];
    l.id = ids[i];
    l.obs.push_back({t_ns, uv[i], bearings[i]});
  }
  if (frames_.empty()) {
    f.keyframe = f.classified = true;  // the first frame is the parallax reference
    frames_.push_back(std::move(f));
    return Slide::kNone;
  }
  // The previous newest becomes the second newest: classify it against the last keyframe.
  WindowFrame& second = frames_.back();
  if (!second.classified) {
    const WindowFrame* reference = nullptr;
    for (auto it = frames_.rbegin() + 1; it != frames_.rend(); ++it) {
      if (it->keyframe) {
        reference = &*it;
        break;
      }
    }
    if (!reference) reference = &frames_.front();
    const auto [parallax, shared] = Parallax(*reference, second);
    second.keyframe = parallax >= o_.min_parallax_px || shared < o_.min_tracked;
    second.classified = true;
  }
  frames_.push_back(std::move(f));
  if (static_cast<int>(frames_.size()) <= o_.window_size) return Slide::kNone;
  return frames_[frames_.size() - 2].keyframe ? Slide::kMarginalizeOldest : Slide::kDropSecondNewest;
}

std::vector<uint64_t> KeyframeWindow::AnchoredInOldest() const {
  std::vector<uint64_t> out;
  if (frames_.empty()) return out;
  for (uint64_t id : frames_.front().ids) {
    const auto it = landmarks_.find(id);
    if (it != landmarks_.end() && it->second.triangulated && it->second.obs.front().frame_ns == frames_.front().t_ns) {
      out.push_back(id);
    }
  }
  return out;
}

void KeyframeWindow::RemoveOldest(const TransferFn& transfer) {
  if (frames_.empty()) return;
  RemoveFrame(0, transfer);
  ++marginalized_;
  if (!frames_.empty()) frames_.front().keyframe = true;  // the new reference of the window
}

void KeyframeWindow::DropSecondNewest(const TransferFn& transfer) {
  if (frames_.size() < 2) return;
  RemoveFrame(frames_.size() - 2, transfer);
  ++dropped_;
}

void KeyframeWindow::RemoveFrame(size_t index, const TransferFn& transfer) {
  const WindowFrame frame = frames_[index];
  frames_.erase(frames_.begin() + static_cast<long>(index));
  const int64_t newest = frames_.empty() ? 0 : frames_.back().t_ns;
  for (uint64_t id : frame.ids) {
    const auto it = landmarks_.find(id);
    if (it == landmarks_.end()) continue;
    Landmark& l = it->second;
    const auto pos = std::find_if(l.obs.begin(), l.obs.end(), [&](const Observation& o) { return o.frame_ns == frame.t_ns; });
    if (pos == l.obs.end()) continue;
    if (pos == l.obs.begin() && l.triangulated) {
      std::optional<double> rho;
      if (l.obs.size() >= 3) rho = transfer(l);  // at least 2 observations must remain
      if (!rho) {
        landmarks_.erase(it);
        continue;
      }
      l.rho = *rho;
      l.rho_lidar = l.rho_lidar_sigma = 0.0;
    }
    l.obs.erase(pos);
    // A landmark no longer tracked with a single observation can never be triangulated.
    if (l.obs.empty() || (l.obs.size() < 2 && l.obs.back().frame_ns != newest)) landmarks_.erase(it);
  }
}

void KeyframeWindow::RemoveObservation(uint64_t id, int64_t frame_ns) {
  const auto it = landmarks_.find(id);
  if (it == landmarks_.end()) return;
  Landmark& l = it->second;
  const auto pos = std::find_if(l.obs.begin(), l.obs.end(), [&](const Observation& o) { return o.frame_ns == frame_ns; });
  if (pos == l.obs.end()) return;
  if (pos == l.obs.begin() || l.obs.size() <= 1) {
    // The anchor ray defines the landmark: without it, the landmark starts over.
    for (WindowFrame& f : frames_) f.ids.erase(std::remove(f.ids.begin(), f.ids.end(), id), f.ids.end());
    landmarks_.erase(it);
    return;
  }
  l.obs.erase(pos);
  for (WindowFrame& f : frames_) {
    if (f.t_ns == frame_ns) f.ids.erase(std::remove(f.ids.begin(), f.ids.end(), id), f.ids.end());
  }
}

}  // namespace clic::visual
