// The keyframe window's bookkeeping: constant size, which frame leaves, anchors and their transfer.
#include <gtest/gtest.h>

#include <cmath>

#include "clic/visual/keyframe_window.h"

namespace clic::visual {
namespace {

constexpr double kFocal = 460.0;  // the window's virtual focal length

/// Features 0..n-1 seen along bearings that all turn by `shift_px` (on the virtual focal) about
/// the camera's y axis, relative to frame 0: a pure parallax of shift_px per frame index.
struct Frame {
  std::vector<uint64_t> ids;
  std::vector<Eigen::Vector2d> uv;
  std::vector<Eigen::Vector3d> bearings;
};

Frame MakeFrame(int n, double angle_rad, uint64_t first_id = 0) {
  Frame f;
  for (int i = 0; i < n; ++i) {
    const double a = -0.3 + 0.6 * i / std::max(1, n - 1) + angle_rad;
    f.ids.push_back(first_id + static_cast<uint64_t>(i));
    f.bearings.push_back(Eigen::Vector3d(std::sin(a), 0.05 * i / n, std::cos(a)).normalized());
    f.uv.push_back(Eigen::Vector2d(kFocal * std::tan(a), 0.0));
  }
  return f;
}

KeyframeWindow::Slide Add(KeyframeWindow* w, int64_t t, const Frame& f) {
  return w->Add(t, Eigen::Quaterniond::Identity(), f.ids, f.uv, f.bearings);
}

KeyframeOptions Options(int size) {
  KeyframeOptions o;
  o.window_size = size;
  o.min_parallax_px = 10.0;
  o.min_tracked = 20;
  return o;
}

TEST(KeyframeWindow, ParallaxIsRotationCompensated) {
  KeyframeWindow w(Options(10));
  const Frame a = MakeFrame(40, 0.0), b = MakeFrame(40, 15.0 / kFocal);
  Add(&w, 1, a);
  // Frame b's bearings are a's turned by 15 px; if the camera turned by exactly that, no parallax.
  const Eigen::Quaterniond turned(Eigen::AngleAxisd(-15.0 / kFocal, Eigen::Vector3d::UnitY()));
  w.Add(2, turned, b.ids, b.uv, b.bearings);
  const auto [compensated, shared] = w.Parallax(w.Frames()[0], w.Frames()[1]);
  EXPECT_EQ(shared, 40);
  EXPECT_NEAR(compensated, 0.0, 1e-9);
  KeyframeWindow still(Options(10));
  Add(&still, 1, a);
  Add(&still, 2, b);
  EXPECT_NEAR(still.Parallax(still.Frames()[0], still.Frames()[1]).first, 15.0, 0.05);  // bearings slightly off-plane
}

TEST(KeyframeWindow, LowParallaxFramesAreDroppedAndTheSizeStaysConstant) {
  KeyframeWindow w(Options(5));
  int drops = 0;
  for (int k = 0; k < 30; ++k) {
    const auto slide = Add(&w, 100 + k, MakeFrame(40, 0.1 / kFocal * k));  // 0.1 px per frame
    if (slide == KeyframeWindow::Slide::kDropSecondNewest) {
      w.DropSecondNewest([](const Landmark&) { return std::optional<double>(); });
      ++drops;
    }
    ASSERT_NE(slide, KeyframeWindow::Slide::kMarginalizeOldest) << "frame " << k;
    EXPECT_LE(w.Size(), 5);
    EXPECT_EQ(w.Frames().back().t_ns, 100 + k) << "the newest frame is always in the window";
  }
  EXPECT_EQ(drops, 25);
  EXPECT_EQ(w.Frames().front().t_ns, 100) << "without parallax the first keyframe stays";
}

TEST(KeyframeWindow, ParallaxKeyframesMarginalizeTheOldest) {
  KeyframeWindow w(Options(5));
  int marginalized = 0;
  for (int k = 0; k < 12; ++k) {
    const auto slide = Add(&w, 100 + k, MakeFrame(40, 12.0 / kFocal * k));  // 12 px per frame
    ASSERT_NE(slide, KeyframeWindow::Slide::kDropSecondNewest) << "frame " << k;
    if (slide == KeyframeWindow::Slide::kMarginalizeOldest) {
      const int64_t oldest = w.Frames().front().t_ns;
      w.RemoveOldest([](const Landmark&) { return std::optional<double>(); });
      EXPECT_GT(w.Frames().front().t_ns, oldest);
      ++marginalized;
    }
    EXPECT_LE(w.Size(), 5);
  }
  EXPECT_EQ(marginalized, 7);
  EXPECT_EQ(w.KeyframesMarginalized(), 7);
  EXPECT_EQ(w.Frames().front().t_ns, 107);
}

TEST(KeyframeWindow, FewSharedFeaturesMakeAKeyframe) {
  KeyframeWindow w(Options(3));
  Add(&w, 1, MakeFrame(40, 0.0));
  Add(&w, 2, MakeFrame(10, 0.0));         // shares 10 < 20 features with frame 1
  const auto slide = Add(&w, 3, MakeFrame(10, 0.0));
  EXPECT_EQ(slide, KeyframeWindow::Slide::kNone);  // not over size yet
  EXPECT_TRUE(w.Frames()[1].keyframe);
  // Frame 3 shares its 10 features with keyframe 2: still too few, so a keyframe without parallax.
  EXPECT_EQ(Add(&w, 4, MakeFrame(10, 0.0)), KeyframeWindow::Slide::kMarginalizeOldest);
  EXPECT_TRUE(w.Frames()[2].keyframe);
}

TEST(KeyframeWindow, AnchorTransferAndLandmarkRemoval) {
  KeyframeWindow w(Options(10));
  for (int k = 0; k < 4; ++k) Add(&w, 10 * (k + 1), MakeFrame(5, 0.02 * k));
  for (auto& [id, l] : w.Landmarks()) {
    l.triangulated = true;
    l.rho = 0.5;
  }
  ASSERT_EQ(w.AnchoredInOldest().size(), 5u);
  EXPECT_TRUE(w.Has(1, 30, 10));
  EXPECT_FALSE(w.Has(1, 30, 20)) << "another anchor";
  EXPECT_FALSE(w.Has(1, 35, 10)) << "no such observation";
  // Transfer: landmark 0 gets a new inverse distance, the others are dropped by the caller.
  w.RemoveOldest([](const Landmark& l) { return l.id == 0 ? std::optional<double>(0.25) : std::nullopt; });
  ASSERT_EQ(w.Landmarks().size(), 1u);
  const Landmark& l = w.Landmarks().at(0);
  EXPECT_EQ(l.obs.front().frame_ns, 20) << "the anchor moved to the next observation";
  EXPECT_EQ(l.obs.size(), 3u);
  EXPECT_DOUBLE_EQ(l.rho, 0.25);
  EXPECT_EQ(w.AnchoredInOldest().size(), 1u);
  EXPECT_FALSE(w.Has(1, 30, 10)) << "dropped";
  EXPECT_FALSE(w.Has(0, 30, 10)) << "re-anchored: a factor made with the old anchor no longer fits";
  EXPECT_TRUE(w.Has(0, 30, 20));
  // Removing a non-anchor observation keeps the landmark; removing the anchor ends it.
  w.RemoveObservation(0, 40);
  ASSERT_EQ(w.Landmarks().count(0), 1u);
  EXPECT_FALSE(w.Has(0, 40, 20));
  EXPECT_EQ(w.Landmarks().at(0).obs.size(), 2u);
  w.RemoveObservation(0, 20);
  EXPECT_EQ(w.Landmarks().count(0), 0u);
}

TEST(KeyframeWindow, OlderFramesAreRejected) {
  KeyframeWindow w(Options(4));
  Add(&w, 10, MakeFrame(5, 0.0));
  EXPECT_EQ(Add(&w, 10, MakeFrame(5, 0.0)), KeyframeWindow::Slide::kNone);
  EXPECT_EQ(Add(&w, 5, MakeFrame(5, 0.0)), KeyframeWindow::Slide::kNone);
  EXPECT_EQ(w.Size(), 1);
  EXPECT_EQ(w.Landmarks().at(0).obs.size(), 1u);
}

}  // namespace
}  // namespace clic::visual
