// The KLT feature tracker (see feature_tracker.h). The outlier test is a RANSAC of the epipolar
// geometry on the features' unit bearings (clic/visual/epipolar.h, the threshold in pixels at the
// image centre): of the translation's direction when the gyro gives the rotation, else of the
// essential matrix (like VINS-Mono's fundamental matrix, but valid for fisheye rays beyond 90 deg).
#include "clic/visual/feature_tracker.h"

#include "clic/visual/epipolar.h"

#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

namespace clic::visual {
namespace {

/// Pixels per radian of the camera at its principal point (the angular scale of a pixel error).
double PixelsPerRadian(const CameraModel& camera) {
  Eigen::Vector2d c, d;
  const double eps = 1e-3;
  if (!camera.Project(Eigen::Vector3d(0.0, 0.0, 1.0), &c) ||
      !camera.Project(Eigen::Vector3d(std::sin(eps), 0.0, std::cos(eps)), &d)) {
    return 460.0;
  }
  return (d - c).norm() / eps;
}

}  // namespace

struct FeatureTracker::Impl {
  TrackerOptions o;
  std::shared_ptr<const CameraModel> camera;
  cv::Ptr<cv::CLAHE> clahe;
  cv::Mat valid;  ///< 255 where features may be (border, fisheye circle)
  cv::Mat prev;
  std::vector<cv::Mat> prev_pyramid;
  std::vector<cv::Point2f> pts;
  std::vector<uint64_t> ids;
  std::vector<int> lengths;
  uint64_t next_id = 0;
  int64_t prev_ns = 0;
  double pixels_per_radian = 460.0;
  std::mt19937 rng{12345};

  bool Valid(const cv::Point2f& p) const {
    const int u = static_cast<int>(std::lround(p.x)), v = static_cast<int>(std::lround(p.y));
    if (u < 0 || v < 0 || u >= valid.cols || v >= valid.rows) return false;
    return valid.at<uint8_t>(v, u) != 0;
  }

  void MakeMask(int width, int height) {
    valid = cv::Mat(height, width, CV_8UC1, cv::Scalar(0));
    const int b = static_cast<int>(std::ceil(o.border));
    if (width > 2 * b && height > 2 * b) valid(cv::Rect(b, b, width - 2 * b, height - 2 * b)).setTo(255);
    if (o.mask_radius > 0.0) {
      Eigen::Vector2d c;
      if (!camera->Project(Eigen::Vector3d(0.0, 0.0, 1.0), &c)) c = Eigen::Vector2d(width / 2.0, height / 2.0);
      cv::Mat circle(height, width, CV_8UC1, cv::Scalar(0));
      cv::circle(circle, cv::Point(static_cast<int>(std::lround(c.x())), static_cast<int>(std::lround(c.y()))),
                 static_cast<int>(o.mask_radius) - (o.window + 1) / 2, cv::Scalar(255), cv::FILLED);
      cv::bitwise_and(valid, circle, valid);
    }
  }

  /// Where the previous features should land if the camera only rotates by R_prev_cur.
  std::vector<cv::Point2f> Predict(const Eigen::Quaterniond& R_prev_cur) const {
    std::vector<cv::Point2f> out = pts;
    const Eigen::Matrix3d R_cur_prev = R_prev_cur.conjugate().toRotationMatrix();
    for (size_t i = 0; i < pts.size(); ++i) {
      Eigen::Vector3d f;
      Eigen::Vector2d uv;
      if (!camera->Lift(Eigen::Vector2d(pts[i].x, pts[i].y), &f)) continue;
      if (!camera->Project(R_cur_prev * f, &uv) || !camera->InImage(uv)) continue;
      out[i] = cv::Point2f(static_cast<float>(uv.x()), static_cast<float>(uv.y()));
    }
    return out;
  }

  /// RANSAC inliers of the epipolar geometry between the two sets of pixels: with the rotation
  /// known (the gyro's), of the translation's direction alone; else of the essential matrix (all if
  /// < 12 pairs or on failure).
  std::vector<uint8_t> Ransac(const std::vector<cv::Point2f>& a, const std::vector<cv::Point2f>& b,
                              const std::optional<Eigen::Quaterniond>& R_prev_cur) {
    const size_t n = a.size();
    std::vector<uint8_t> inlier(n, 1);
    std::vector<Eigen::Vector3d> f1(n), f2(n);
    std::vector<int> usable;
    for (size_t i = 0; i < n; ++i) {
      if (camera->Lift(Eigen::Vector2d(a[i].x, a[i].y), &f1[i]) && camera->Lift(Eigen::Vector2d(b[i].x, b[i].y), &f2[i])) {
        usable.push_back(static_cast<int>(i));
      } else {
        inlier[i] = 0;
      }
    }
    if (usable.size() < 12) return inlier;
    const double threshold = o.ransac_threshold / pixels_per_radian;
    std::vector<int> best;
    if (R_prev_cur) {
      const Eigen::Matrix3d R_cur_prev = R_prev_cur->conjugate().toRotationMatrix();
      for (int i : usable) f1[static_cast<size_t>(i)] = R_cur_prev * f1[static_cast<size_t>(i)];
      best = TranslationRansac(f1, f2, usable, threshold, &rng);
    } else {
      best = EssentialRansac(f1, f2, usable, threshold, &rng);
    }
    for (int i : usable) inlier[static_cast<size_t>(i)] = 0;
    for (int i : best) inlier[static_cast<size_t>(i)] = 1;
    return inlier;
  }

  void ClearTracks() {
    pts.clear();
    ids.clear();
    lengths.clear();
  }

  /// The previous image's features into this one's pyramid: KLT (from where the rotation predicts
  /// them, if given), the forward-backward check, the RANSAC.
  void Follow(const std::vector<cv::Mat>& pyramid, const std::optional<Eigen::Quaterniond>& R_prev_cur,
              TrackerStats* stats) {
    const cv::Size win(o.window, o.window);
    const cv::TermCriteria criteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 30, 0.01);
    std::vector<cv::Point2f> next = R_prev_cur ? Predict(*R_prev_cur) : pts;
    std::vector<uint8_t> status, back_status;
    std::vector<float> err;
    cv::calcOpticalFlowPyrLK(prev_pyramid, pyramid, pts, next, status, err, win, o.pyramid_levels, criteria,
                             cv::OPTFLOW_USE_INITIAL_FLOW);
    // Backward from where the feature was: a correct track returns there within a pixel or so,
    // so one pyramid level above the image is enough (and a third of the cost).
    std::vector<cv::Point2f> back = pts;
    const cv::TermCriteria back_criteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 10, 0.01);
    cv::calcOpticalFlowPyrLK(pyramid, prev_pyramid, next, back, back_status, err, win, std::min(1, o.pyramid_levels),
                             back_criteria, cv::OPTFLOW_USE_INITIAL_FLOW);
    std::vector<cv::Point2f> kept_prev, kept;
    std::vector<uint64_t> kept_ids;
    std::vector<int> kept_len;
    for (size_t i = 0; i < pts.size(); ++i) {
      const cv::Point2f d = back[i] - pts[i];
      if (!status[i] || !back_status[i] || d.dot(d) > o.max_fb_error * o.max_fb_error || !Valid(next[i])) {
        ++stats->lost_klt;
        continue;
      }
      kept_prev.push_back(pts[i]);
      kept.push_back(next[i]);
      kept_ids.push_back(ids[i]);
      kept_len.push_back(lengths[i] + 1);
    }
    const std::vector<uint8_t> inlier = Ransac(kept_prev, kept, R_prev_cur);
    ClearTracks();
    for (size_t i = 0; i < kept.size(); ++i) {
      if (!inlier[i]) {
        ++stats->rejected_ransac;
        continue;
      }
      pts.push_back(kept[i]);
      ids.push_back(kept_ids[i]);
      lengths.push_back(kept_len[i]);
    }
    stats->tracked = static_cast<int>(pts.size());
  }

  /// Keeps the longest tracks where features crowd (min_distance apart); returns the mask of
  /// where new corners may go.
  cv::Mat KeepSpread() {
    std::vector<size_t> order(pts.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return lengths[a] > lengths[b]; });
    cv::Mat mask = valid.clone();
    const int radius = static_cast<int>(std::lround(o.min_distance));
    std::vector<cv::Point2f> kept_pts;
    std::vector<uint64_t> kept_ids;
    std::vector<int> kept_len;
    for (size_t i : order) {
      const cv::Point p(static_cast<int>(std::lround(pts[i].x)), static_cast<int>(std::lround(pts[i].y)));
      if (mask.at<uint8_t>(p.y, p.x) == 0) continue;  // Valid() was checked: p is inside the image
      kept_pts.push_back(pts[i]);
      kept_ids.push_back(ids[i]);
      kept_len.push_back(lengths[i]);
      cv::circle(mask, p, radius, cv::Scalar(0), cv::FILLED);
    }
    pts.swap(kept_pts);
    ids.swap(kept_ids);
    lengths.swap(kept_len);
    return mask;
  }

  /// Tops the features up with up to `wanted` new Shi-Tomasi corners where mask allows.
  void Detect(const cv::Mat& cur, const std::vector<cv::Mat>& pyramid, int wanted, cv::Mat* mask,
              TrackerStats* stats) {
    std::vector<cv::Point2f> corners;
    if (o.detect_half_resolution) {
      // Shi-Tomasi on the image downsampled by 2 (a quarter of the pixels), then sub-pixel on the
      // full image: pixel i of the half image covers full pixels 2i and 2i + 1.
      cv::Mat half, half_mask;
      if (pyramid.size() > 2) half = pyramid[2];  // level 1 of the KLT pyramid (with derivatives: [I0 dI0 I1 ...])
      else cv::pyrDown(cur, half);
      cv::resize(*mask, half_mask, half.size(), 0.0, 0.0, cv::INTER_NEAREST);
      cv::goodFeaturesToTrack(half, corners, wanted, o.quality, 0.5 * o.min_distance, half_mask, o.block_size);
      for (cv::Point2f& c : corners) c = 2.0f * c + cv::Point2f(0.5f, 0.5f);
    } else {
      cv::goodFeaturesToTrack(cur, corners, wanted, o.quality, o.min_distance, *mask, o.block_size);
    }
    if (!corners.empty()) {
      const int half_window = o.detect_half_resolution ? 3 : 2;
      cv::cornerSubPix(cur, corners, cv::Size(half_window, half_window), cv::Size(-1, -1),
                       cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 10, 0.01));
    }
    for (const cv::Point2f& c : corners) {
      if (!Valid(c)) continue;
      const cv::Point p(static_cast<int>(std::lround(c.x)), static_cast<int>(std::lround(c.y)));
      if (mask->at<uint8_t>(p.y, p.x) == 0) continue;  // moved next to a kept feature
      pts.push_back(c);
      ids.push_back(next_id++);
      lengths.push_back(1);
      ++stats->detected;
    }
  }
};

FeatureTracker::FeatureTracker(const TrackerOptions& options, std::shared_ptr<const CameraModel> camera)
    : impl_(std::make_unique<Impl>()) {
  impl_->o = options;
  impl_->camera = std::move(camera);
  if (options.equalize) impl_->clahe = cv::createCLAHE(3.0, cv::Size(8, 8));
  impl_->MakeMask(impl_->camera->Width(), impl_->camera->Height());
  impl_->pixels_per_radian = PixelsPerRadian(*impl_->camera);
}

FeatureTracker::~FeatureTracker() = default;

TrackedFrame FeatureTracker::Track(const Image& image, const std::optional<Eigen::Quaterniond>& R_prev_cur) {
  Impl& s = *impl_;
  stats_ = TrackerStats();
  TrackedFrame out;
  out.t_ns = image.t_ns;
  if (image.width != s.camera->Width() || image.height != s.camera->Height() ||
      image.data.size() != static_cast<size_t>(image.width) * static_cast<size_t>(image.height)) {
    return out;  // the caller checks the size; an image of another size resets nothing
  }
  const cv::Mat raw(image.height, image.width, CV_8UC1, const_cast<uint8_t*>(image.data.data()));
  cv::Mat cur;
  if (s.clahe) s.clahe->apply(raw, cur);
  else cur = raw.clone();

  if (!s.pts.empty() && image.t_ns - s.prev_ns > static_cast<int64_t>(s.o.max_gap_s * 1e9)) {
    s.ClearTracks();  // too long since the previous image: nothing of it is tracked
  }
  s.prev_ns = image.t_ns;
  // One pyramid per image, shared by the forward and backward passes and the next image.
  std::vector<cv::Mat> pyramid;
  cv::buildOpticalFlowPyramid(cur, pyramid, cv::Size(s.o.window, s.o.window), s.o.pyramid_levels);
  if (!s.pts.empty() && !s.prev_pyramid.empty()) {
    s.Follow(pyramid, R_prev_cur, &stats_);
  } else {
    s.ClearTracks();
  }
  cv::Mat mask = s.KeepSpread();
  const int wanted = s.o.max_features - static_cast<int>(s.pts.size());
  if (wanted > 0 && (wanted >= s.o.min_new_features || s.pts.empty())) s.Detect(cur, pyramid, wanted, &mask, &stats_);
  s.prev = cur;
  s.prev_pyramid = std::move(pyramid);
  out.features.reserve(s.pts.size());
  for (size_t i = 0; i < s.pts.size(); ++i) {
    out.features.push_back({s.ids[i], Eigen::Vector2d(s.pts[i].x, s.pts[i].y), s.lengths[i]});
  }
  return out;
}

}  // namespace clic::visual
