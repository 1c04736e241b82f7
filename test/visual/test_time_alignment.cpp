#include "clic/visual/time_alignment.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "clic/lie/so3.h"

namespace clic::visual {
namespace {

/// A camera turning by w(t) = amp * sin(2 pi f t + phase) per axis, images at 20 Hz stamped
/// t - t_c_true.
struct Scene {
  double amp = 2.0;
  Eigen::Quaterniond R_i_c = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d(1, -1, 0.5).normalized()));

  Eigen::Vector3d Rate(double t) const {
    return amp * Eigen::Vector3d(std::sin(2 * M_PI * 1.3 * t), std::sin(2 * M_PI * 2.1 * t + 1.0),
                                 std::sin(2 * M_PI * 3.4 * t + 2.0));
  }
  /// R_w_i(t): the rate integrated finely from t = 0 (a table every 0.1 ms, slerp in between).
  std::vector<Eigen::Quaterniond> table;
  Eigen::Quaterniond Attitude(double t) const {
    const double x = std::clamp(t / 1e-4, 0.0, static_cast<double>(table.size() - 1));
    const size_t k = std::min(static_cast<size_t>(x), table.size() - 2);
    return table[k].slerp(x - static_cast<double>(k), table[k + 1]);
  }
  /// The exact rotation over [from, to] (the estimator's gyro integration is tested on its own).
  std::optional<Eigen::Quaterniond> GyroRotation(int64_t from, int64_t to) const {
    if (from < 0 || to > end_ns || to <= from) return std::nullopt;
    return (Attitude(from * 1e-9).conjugate() * Attitude(to * 1e-9)).normalized();
  }
  int64_t end_ns = 0;
};

/// walk: the camera also walks (1.4 m/s with a bob and a sway in step with its turning) among
/// landmarks 2-12 m away, whose parallax then fills the rays; otherwise far landmarks only.
std::vector<RayPair> Pairs(const Scene& s, double t_c_true, double duration, double ray_noise, double outliers,
                           std::mt19937* rng, bool walk = false) {
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const auto position = [&](double t) {
    return walk ? Eigen::Vector3d(1.4 * t, 0.03 * std::sin(2 * M_PI * 2.1 * t + 1.0), 0.05 * std::sin(2 * M_PI * 1.3 * t))
                : Eigen::Vector3d::Zero();
  };
  std::vector<Eigen::Vector3d> landmarks;  // points (walk) or directions
  for (int i = 0; i < 60; ++i) {
    if (walk) {
      const double side = u(*rng) < 0.5 ? -1.0 : 1.0;
      landmarks.emplace_back(1.4 * duration * u(*rng), side * (2.0 + 10.0 * u(*rng)), 4.0 * n(*rng));
    } else {
      landmarks.push_back(Eigen::Vector3d(n(*rng), n(*rng), n(*rng)).normalized());
    }
  }
  std::vector<RayPair> pairs;
  const auto rays = [&](double t, std::vector<Eigen::Vector3d>* out) {
    const Eigen::Quaterniond R_w_c = s.Attitude(t) * s.R_i_c;
    for (const Eigen::Vector3d& x : landmarks) {
      Eigen::Vector3d f = R_w_c.conjugate() * (walk ? Eigen::Vector3d(x - position(t)) : x);
      if (u(*rng) < outliers) f = Eigen::Vector3d(n(*rng), n(*rng), n(*rng));
      out->push_back((f.normalized() + ray_noise * Eigen::Vector3d(n(*rng), n(*rng), n(*rng))).normalized());
    }
  };
  for (double t = 0.5; t + 0.05 < duration - 0.5; t += 0.05) {
    RayPair p;
    p.prev_ns = std::llround((t - t_c_true) * 1e9);
    p.cur_ns = std::llround((t + 0.05 - t_c_true) * 1e9);
    rays(t, &p.prev);
    rays(t + 0.05, &p.cur);
    pairs.push_back(std::move(p));
  }
  return pairs;
}

Scene MakeScene(double amp, double duration) {
  Scene s;
  s.amp = amp;
  s.end_ns = static_cast<int64_t>(duration * 1e9);
  s.table.push_back(Eigen::Quaterniond::Identity());
  for (int k = 0; k * 1e-4 < duration + 0.1; ++k) {
    s.table.push_back((s.table.back() * so3::Exp((s.Rate((k + 0.5) * 1e-4) * 1e-4).eval())).normalized());
  }
  return s;
}

TEST(AlignCameraTime, FindsTheOffsetOfATurningCameraFromAnyStartInTheRange) {
  const Scene s = MakeScene(2.0, 5.0);
  const auto gyro = [&](int64_t a, int64_t b) { return s.GyroRotation(a, b); };
  std::mt19937 rng(3);
  for (bool walk : {false, true}) {
    for (double truth : {-0.020, 0.0, 0.017}) {
      const auto pairs = Pairs(s, truth, 5.0, 0.002, 0.1, &rng, walk);
      for (double start : {-0.02, 0.0, 0.02}) {
        const TimeAlignment a = AlignCameraTime(pairs, gyro, s.R_i_c, start, {});
        ASSERT_TRUE(a.ok) << "walk " << walk << " truth " << truth << " start " << start;
        // Measured: within 0.6 ms, walking too (the translation's parallax does not bias it); a
        // coarse start for the smoother, which refines it.
        EXPECT_NEAR(a.t_c, truth, 1e-3) << "walk " << walk << " start " << start;
        EXPECT_LT(a.cost_min, 0.5 * a.cost_ends);
      }
    }
  }
}

TEST(AlignCameraTime, RefusesWhenTheCameraDoesNotTurnOrTheOffsetIsOutOfRange) {
  std::mt19937 rng(4);
  const Scene still = MakeScene(0.0, 5.0);
  const auto gyro_still = [&](int64_t a, int64_t b) { return still.GyroRotation(a, b); };
  EXPECT_FALSE(AlignCameraTime(Pairs(still, 0.01, 5.0, 0.002, 0.1, &rng), gyro_still, still.R_i_c, 0.0, {}).ok);
  const Scene turning = MakeScene(2.0, 5.0);
  const auto gyro = [&](int64_t a, int64_t b) { return turning.GyroRotation(a, b); };
  const auto pairs = Pairs(turning, 0.08, 5.0, 0.002, 0.1, &rng);
  EXPECT_FALSE(AlignCameraTime(pairs, gyro, turning.R_i_c, 0.0, {}).ok);  // 80 ms: beyond the 50 ms searched
  const std::vector<RayPair> few(pairs.begin(), pairs.begin() + 5);
  EXPECT_FALSE(AlignCameraTime(few, gyro, turning.R_i_c, 0.0, {}).ok);
}

}  // namespace
}  // namespace clic::visual
