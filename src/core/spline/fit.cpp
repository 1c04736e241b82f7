#include "clic/spline/fit.h"

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>

namespace clic::spline {
namespace {

constexpr int kN = CubicTrajectory::kOrder;
using Triplets = std::vector<Eigen::Triplet<double>>;

bool SortedDistinct(const std::vector<TimedPose>& samples) {
  for (size_t k = 1; k < samples.size(); ++k) {
    if (samples[k].t_ns <= samples[k - 1].t_ns) return false;
  }
  return samples.size() >= 2;
}

/// Pose of the samples at t_ns by linear interpolation / slerp (clamped at the ends).
TimedPose Interpolate(const std::vector<TimedPose>& samples, int64_t t_ns) {
  auto it = std::lower_bound(samples.begin(), samples.end(), t_ns,
                             [](const TimedPose& s, int64_t t) { return s.t_ns < t; });
  if (it == samples.begin()) return samples.front();
  if (it == samples.end()) return samples.back();
  const TimedPose& b = *it;
  const TimedPose& a = *(it - 1);
  const double f = static_cast<double>(t_ns - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns);
  TimedPose out;
  out.t_ns = t_ns;
  out.q_w_b = a.q_w_b.slerp(f, b.q_w_b);
  out.p_w_b = (1.0 - f) * a.p_w_b + f * b.p_w_b;
  return out;
}

/// Sparse solve of (H + reg I) x = g; returns false if the factorization fails.
bool SolveSparse(int n, const Triplets& h_triplets, const Eigen::MatrixXd& g, Eigen::MatrixXd* x) {
  Eigen::SparseMatrix<double> h(n, n);
  h.setFromTriplets(h_triplets.begin(), h_triplets.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(h);
  if (solver.info() != Eigen::Success) return false;
  *x = solver.solve(g);
  return solver.info() == Eigen::Success;
}

/// Positions: min sum_k |sum_m b_km p_{s_k+m} - p_k|^2 + reg sum_i |p_{i-1} - 2 p_i + p_{i+1}|^2.
bool FitPositions(const std::vector<TimedPose>& samples, double reg, CubicTrajectory* traj) {
  const int n = static_cast<int>(traj->NumKnots());
  Triplets h;
  Eigen::MatrixXd g = Eigen::MatrixXd::Zero(n, 3);
  for (const TimedPose& s : samples) {
    const auto sp = traj->Locate(s.t_ns);
    if (!sp) continue;
    const Eigen::Matrix<double, kN, 1> w = Basis<kN>::Weights(sp->u, 0, 1.0);
    for (int a = 0; a < kN; ++a) {
      g.row(sp->segment + a) += w(a) * s.p_w_b.transpose();
      for (int b = 0; b < kN; ++b) h.emplace_back(sp->segment + a, sp->segment + b, w(a) * w(b));
    }
  }
  const double c[3] = {1.0, -2.0, 1.0};
  for (int i = 1; i + 1 < n; ++i) {
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) h.emplace_back(i - 1 + a, i - 1 + b, reg * c[a] * c[b]);
    }
  }
  for (int i = 0; i < n; ++i) h.emplace_back(i, i, reg * 1e-3);  // pins a constant offset if needed
  Eigen::MatrixXd x;
  if (!SolveSparse(n, h, g, &x)) return false;
  for (int i = 0; i < n; ++i) traj->PositionKnot(i) = x.row(i).transpose();
  return true;
}

/// One Gauss-Newton step on the rotation knots; returns the step's max norm (or -1 on failure).
double RotationStep(const std::vector<TimedPose>& samples, double reg, CubicTrajectory* traj) {
  const int n = static_cast<int>(traj->NumKnots());
  Triplets h;
  Eigen::MatrixXd g = Eigen::MatrixXd::Zero(3 * n, 1);
  CubicTrajectory::So3Jac jac;
  for (const TimedPose& s : samples) {
    const auto r_t = traj->Rotation(s.t_ns, &jac);
    if (!r_t) continue;
    const Eigen::Vector3d r = so3::Minus(*r_t, s.q_w_b);
    const Eigen::Matrix3d jr_inv = so3::RightJacobianInverse(r);
    Eigen::Matrix3d j[kN];
    for (int m = 0; m < kN; ++m) j[m] = jr_inv * jac.d_knot[m];
    for (int a = 0; a < kN; ++a) {
      const int row = 3 * static_cast<int>(jac.start_index + a);
      g.middleRows<3>(row) -= j[a].transpose() * r;
      for (int b = 0; b < kN; ++b) {
        const int col = 3 * static_cast<int>(jac.start_index + b);
        const Eigen::Matrix3d block = j[a].transpose() * j[b];
        for (int u = 0; u < 3; ++u) {
          for (int v = 0; v < 3; ++v) h.emplace_back(row + u, col + v, block(u, v));
        }
      }
    }
  }
  for (int i = 0; i < 3 * n; ++i) h.emplace_back(i, i, reg);
  Eigen::MatrixXd x;
  if (!SolveSparse(3 * n, h, g, &x)) return -1.0;
  double max_step = 0.0;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d delta = x.middleRows<3>(3 * i);
    traj->RotationKnot(i) = so3::Plus(traj->RotationKnot(i), delta);
    max_step = std::max(max_step, delta.norm());
  }
  return max_step;
}

}  // namespace

std::optional<CubicTrajectory> FitTrajectory(const std::vector<TimedPose>& samples,
                                             const FitOptions& options, FitReport* report) {
  if (!SortedDistinct(samples) || options.dt_ns <= 0) return std::nullopt;
  const int64_t t0 = samples.front().t_ns;
  const int64_t span = samples.back().t_ns - t0;
  const int64_t num_knots = (span + options.dt_ns - 1) / options.dt_ns + kN - 1;
  CubicTrajectory traj(options.dt_ns, t0);
  // Knot i of a cubic spline is centred at KnotTime(i - 1): initialize it from the samples there.
  for (int64_t i = 0; i < num_knots; ++i) {
    const TimedPose p = Interpolate(samples, traj.KnotTimeNs(i - (kN - 2) / 2));
    Eigen::Quaterniond q = p.q_w_b;
    if (i > 0 && q.coeffs().dot(traj.RotationKnot(i - 1).coeffs()) < 0.0) q.coeffs() *= -1.0;
    traj.PushKnot(q, p.p_w_b);
  }
  if (!FitPositions(samples, options.regularization, &traj)) return std::nullopt;
  int it = 0;
  for (; it < options.max_iterations; ++it) {
    const double step = RotationStep(samples, options.regularization, &traj);
    if (step < 0.0) return std::nullopt;
    if (step < 1e-12) break;
  }
  if (report) {
    *report = EvaluateFit(traj, samples);
    report->iterations = it;
  }
  return traj;
}

FitReport EvaluateFit(const CubicTrajectory& trajectory, const std::vector<TimedPose>& samples) {
  FitReport r;
  r.num_knots = trajectory.NumKnots();
  double sum_p = 0.0, sum_r = 0.0;
  for (const TimedPose& s : samples) {
    const auto pose = trajectory.PoseAt(s.t_ns);
    if (!pose) continue;
    const double ep = (pose->p_w_b - s.p_w_b).norm();
    const double er = so3::Minus(pose->q_w_b, s.q_w_b).norm();
    sum_p += ep * ep;
    sum_r += er * er;
    r.max_position_m = std::max(r.max_position_m, ep);
    r.max_rotation_rad = std::max(r.max_rotation_rad, er);
    ++r.num_samples;
  }
  if (r.num_samples > 0) {
    r.rms_position_m = std::sqrt(sum_p / static_cast<double>(r.num_samples));
    r.rms_rotation_rad = std::sqrt(sum_r / static_cast<double>(r.num_samples));
  }
  return r;
}

}  // namespace clic::spline
