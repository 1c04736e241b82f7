#include "clic/visual/time_alignment.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>

namespace clic::visual {
namespace {

/// Mean squared truncated epipolar residual over every ray of every pair that the IMU covers, for
/// offset t_c; nothing when a pair is not covered (every candidate must see the same rays). Per
/// pair, with g_i the previous rays turned into the current frame, the translation direction t
/// that fits best (the eigenvector of the smallest eigenvalue of sum (g_i x f_i)(g_i x f_i)^T over
/// the rays within 5 max_angle, then twice over those it leaves within max_angle) gives the residuals t . (g_i x f_i): the
/// parallax of the translation, which depends on the depths and not on t_C, leaves them zero, a
/// mistimed rotation does not.
std::optional<double> Cost(const std::vector<RayPair>& pairs,
                           const std::function<std::optional<Eigen::Quaterniond>(int64_t, int64_t)>& gyro_rotation,
                           const Eigen::Quaterniond& R_i_c, double t_c, double max_angle) {
  const int64_t shift = std::llround(t_c * 1e9);
  double sum = 0.0;
  int64_t n = 0;
  std::vector<Eigen::Vector3d> c;
  for (const RayPair& p : pairs) {
    const auto R_imu = gyro_rotation(p.prev_ns + shift, p.cur_ns + shift);
    if (!R_imu) return std::nullopt;
    // The previous rays in the current camera frame: R_cur_prev = (R_ic^-1 R_prev_cur R_ic)^-1.
    const Eigen::Matrix3d R_cur_prev = (R_i_c.conjugate() * *R_imu * R_i_c).conjugate().toRotationMatrix();
    c.clear();
    for (size_t i = 0; i < p.prev.size(); ++i) c.push_back((R_cur_prev * p.prev[i]).cross(p.cur[i]));
    Eigen::Vector3d t = Eigen::Vector3d::UnitZ();
    for (int round = 0; round < 3; ++round) {
      Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
      for (const Eigen::Vector3d& v : c) {
        // First without the rays turned farthest (outliers), then without those t leaves beyond max_angle.
        if (round == 0 ? v.norm() < 5.0 * max_angle : std::abs(t.dot(v)) < max_angle) M += v * v.transpose();
      }
      t = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(M).eigenvectors().col(0);
    }
    for (const Eigen::Vector3d& v : c) {
      const double r = std::min(max_angle, std::abs(t.dot(v)));
      sum += r * r;
      ++n;
    }
  }
  if (n == 0) return std::nullopt;
  return sum / static_cast<double>(n);
}

}  // namespace

TimeAlignment AlignCameraTime(const std::vector<RayPair>& pairs,
                              const std::function<std::optional<Eigen::Quaterniond>(int64_t, int64_t)>& gyro_rotation,
                              const Eigen::Quaterniond& R_i_c, double t0, const TimeAlignmentOptions& o) {
  TimeAlignment out;
  out.pairs = static_cast<int>(pairs.size());
  if (out.pairs < o.min_pairs || !(o.step_s > 0.0) || !(o.range_s >= o.step_s)) return out;
  const int half = static_cast<int>(std::floor(o.range_s / o.step_s + 1e-9));
  std::vector<double> cost;
  for (int k = -half; k <= half; ++k) {
    const auto c = Cost(pairs, gyro_rotation, R_i_c, t0 + k * o.step_s, o.max_angle);
    if (!c) return out;
    cost.push_back(*c);
  }
  const int best = static_cast<int>(std::min_element(cost.begin(), cost.end()) - cost.begin());
  out.cost_min = cost[static_cast<size_t>(best)];
  out.cost_ends = 0.5 * (cost.front() + cost.back());
  // A minimum on the range's border is no minimum (the offset may be farther still).
  if (best == 0 || best + 1 == static_cast<int>(cost.size()) || !(out.cost_min <= o.max_cost_ratio * out.cost_ends)) {
    return out;
  }
  // The parabola through the minimum and its neighbours.
  const double a = cost[static_cast<size_t>(best - 1)], b = out.cost_min, c = cost[static_cast<size_t>(best + 1)];
  const double denom = a - 2.0 * b + c;
  const double shift = denom > 0.0 ? std::clamp(0.5 * (a - c) / denom, -0.5, 0.5) : 0.0;
  out.t_c = t0 + (best - half + shift) * o.step_s;
  out.ok = true;
  return out;
}

}  // namespace clic::visual
