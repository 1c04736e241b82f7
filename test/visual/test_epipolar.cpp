// The tracker's outlier tests on synthetic bearings: two views of near and far points with a
// known motion, pixel noise and outliers moved off their epipolar plane.
#include "clic/visual/epipolar.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <set>

namespace clic::visual {
namespace {

constexpr double kPixelsPerRadian = 460.0;
constexpr double kThreshold = 1.0 / kPixelsPerRadian;  // 1 px, as tracker.ransac_threshold

struct TwoViews {
  std::vector<Eigen::Vector3d> f1, f2, g;  ///< g: f1 rotated into view 2 by the true rotation
  std::vector<int> near, far, outliers, all;
};

/// Unit vector perpendicular to v (any).
Eigen::Vector3d Perpendicular(const Eigen::Vector3d& v) {
  const Eigen::Vector3d a = std::abs(v.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  return v.cross(a).normalized();
}

/// View 2 = view 1 rotated by R_21 (points x2 = R_21 x1 + t_21). Points within 60 deg of the optical
/// axis; near at 2-10 m, far at 300-2000 m; noise of sigma_px on every bearing; every tenth near point
/// an outlier, moved by 8 px off its epipolar plane.
TwoViews Make(const Eigen::Matrix3d& R_21, const Eigen::Vector3d& t_21, double sigma_px, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> noise(0.0, sigma_px / kPixelsPerRadian);
  TwoViews v;
  const auto perturb = [&](const Eigen::Vector3d& f) {
    const Eigen::Vector3d a = Perpendicular(f), b = f.cross(a);
    return (f + noise(rng) * a + noise(rng) * b).normalized();
  };
  for (int i = 0; i < 150; ++i) {
    Eigen::Vector3d dir(u(rng), u(rng), 1.0);
    dir.head<2>() *= std::tan(60.0 * M_PI / 180.0) / std::sqrt(2.0);
    dir.normalize();
    const bool far = i % 5 == 0;
    const double depth = far ? 300.0 + 850.0 * (u(rng) + 1.0) : 2.0 + 4.0 * (u(rng) + 1.0);
    const Eigen::Vector3d x1 = depth * dir, x2 = R_21 * x1 + t_21;
    Eigen::Vector3d f2 = x2.normalized();
    const int index = static_cast<int>(v.f1.size());
    if (!far && i % 10 == 1) {
      const Eigen::Vector3d normal = t_21.norm() > 0.0 ? t_21.cross(f2).normalized() : Perpendicular(f2);
      f2 = (f2 + 8.0 / kPixelsPerRadian * normal).normalized();
      v.outliers.push_back(index);
    } else {
      (far ? v.far : v.near).push_back(index);
    }
    v.f1.push_back(perturb(dir));
    v.f2.push_back(perturb(f2));
    v.g.push_back(R_21 * v.f1.back());
    v.all.push_back(index);
  }
  return v;
}

int CountIn(const std::vector<int>& subset, const std::vector<int>& result) {
  const std::set<int> r(result.begin(), result.end());
  return static_cast<int>(std::count_if(subset.begin(), subset.end(), [&](int i) { return r.count(i) > 0; }));
}

Eigen::Matrix3d Rotation(double deg, const Eigen::Vector3d& axis) {
  return Eigen::AngleAxisd(deg * M_PI / 180.0, axis.normalized()).toRotationMatrix();
}

TEST(TranslationRansac, KeepsNearAndFarPointsAndRejectsTheOutliersOverAHandheldFrameInterval) {
  // A walking handheld camera between two images at 20 Hz: 6.5 cm and 2 deg.
  const TwoViews v = Make(Rotation(2.0, {0.2, 1.0, 0.1}), Eigen::Vector3d(0.02, 0.01, 0.06), 0.2, 1);
  std::mt19937 rng(7);
  const std::vector<int> in = TranslationRansac(v.g, v.f2, v.all, kThreshold, &rng);
  EXPECT_EQ(CountIn(v.far, in), static_cast<int>(v.far.size()));
  EXPECT_EQ(CountIn(v.near, in), static_cast<int>(v.near.size()));
  EXPECT_EQ(CountIn(v.outliers, in), 0);
  EXPECT_TRUE(std::is_sorted(in.begin(), in.end()));
}

TEST(TranslationRansac, AStillCameraKeepsEveryTrackThatFitsTheRotation) {
  const TwoViews v = Make(Rotation(3.0, {1.0, 0.3, 0.0}), Eigen::Vector3d::Zero(), 0.2, 2);
  std::mt19937 rng(7);
  const std::vector<int> in = TranslationRansac(v.g, v.f2, v.all, kThreshold, &rng);
  EXPECT_EQ(CountIn(v.far, in) + CountIn(v.near, in), static_cast<int>(v.far.size() + v.near.size()));
  EXPECT_EQ(CountIn(v.outliers, in), 0);  // the bad tracks agree on no translation (no majority)
}

TEST(EssentialRansac, KeepsTheInliersAndRejectsTheOutliersOverAWideBaseline) {
  const TwoViews v = Make(Rotation(10.0, {0.0, 1.0, 0.2}), Eigen::Vector3d(0.8, 0.1, 0.3), 0.2, 3);
  std::mt19937 rng(7);
  const std::vector<int> in = EssentialRansac(v.f1, v.f2, v.all, kThreshold, &rng);
  EXPECT_GE(CountIn(v.near, in), static_cast<int>(0.95 * v.near.size()));
  EXPECT_GE(CountIn(v.far, in), static_cast<int>(0.95 * v.far.size()));
  EXPECT_EQ(CountIn(v.outliers, in), 0);
}

}  // namespace
}  // namespace clic::visual
