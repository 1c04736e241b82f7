#pragma once
/// Pieces shared by the cost functions.
///
/// Parameter blocks: rotation knots and quaternion extrinsics are Eigen quaternions (x y z w) on
/// So3Manifold (right perturbation); everything else is Euclidean. Every factor computes its
/// Jacobians in the tangent space, d r / d delta, and hands Ceres an ambient Jacobian J_a with
/// J_a * PlusJacobian(q) = d r / d delta: since PlusJacobian P satisfies P^T P = I / 4 for a unit
/// quaternion, J_a = 4 (d r / d delta) P^T.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cstdint>
#include <initializer_list>
#include <vector>

#include "clic/lie/so3.h"

namespace clic::factor {

constexpr int kOrder = 4;  ///< spline order of every factor (cubic)
/// The last knot of a segment: segment s spans the knots s .. s + kOrder - 1.
constexpr int64_t LastKnot(int64_t segment) { return segment + kOrder - 1; }

/// PlusJacobian of So3Manifold at q (4x3, rows x y z w).
inline Eigen::Matrix<double, 4, 3> QuatPlusJacobian(const Eigen::Quaterniond& q) {
  Eigen::Matrix<double, 4, 3> P;
  P.topRows<3>() = 0.5 * (q.w() * Eigen::Matrix3d::Identity() + so3::Hat(q.vec()));
  P.bottomRows<1>() = -0.5 * q.vec().transpose();
  return P;
}

/// Writes the ambient (R x 4, row-major) Jacobian of a quaternion block from its tangent Jacobian.
template <int R>
void SetQuatJacobian(const Eigen::Quaterniond& q, const Eigen::Matrix<double, R, 3>& J_tangent, double* out) {
  Eigen::Map<Eigen::Matrix<double, R, 4, Eigen::RowMajor>> J(out);
  J = 4.0 * J_tangent * QuatPlusJacobian(q).transpose();
}

/// Writes a Euclidean block's (R x C, row-major) Jacobian.
template <int R, int C>
void SetJacobian(const Eigen::Matrix<double, R, C>& J_in, double* out) {
  Eigen::Map<Eigen::Matrix<double, R, C, (C == 1 && R > 1) ? Eigen::ColMajor : Eigen::RowMajor>> J(out);
  J = J_in;
}

/// The parameter blocks of control points, in the order every spline factor takes them: the
/// rotation knots (x y z w), then the position knots. `Spline`: anything with RotationKnot(i) and
/// PositionKnot(i) returning its knots by reference (spline::CubicTrajectory).
template <typename Spline>
std::vector<double*> RotationBlocks(Spline& spline, int64_t segment) {
  std::vector<double*> blocks;
  for (int m = 0; m < kOrder; ++m) blocks.push_back(spline.RotationKnot(segment + m).coeffs().data());
  return blocks;
}
template <typename Spline>
std::vector<double*> PositionBlocks(Spline& spline, int64_t segment) {
  std::vector<double*> blocks;
  for (int m = 0; m < kOrder; ++m) blocks.push_back(spline.PositionKnot(segment + m).data());
  return blocks;
}
/// A segment's kOrder rotation knots, then its kOrder position knots.
template <typename Spline>
std::vector<double*> SegmentBlocks(Spline& spline, int64_t segment) {
  std::vector<double*> blocks = RotationBlocks(spline, segment);
  for (double* p : PositionBlocks(spline, segment)) blocks.push_back(p);
  return blocks;
}
/// The rotation knots of a list of knot indices (KnotUnion::Knots), then their position knots.
template <typename Spline>
std::vector<double*> KnotListBlocks(Spline& spline, const std::vector<int64_t>& knots) {
  std::vector<double*> blocks;
  for (int64_t k : knots) blocks.push_back(spline.RotationKnot(k).coeffs().data());
  for (int64_t k : knots) blocks.push_back(spline.PositionKnot(k).data());
  return blocks;
}
/// `blocks` followed by `more`.
inline std::vector<double*> Append(std::vector<double*> blocks, std::initializer_list<double*> more) {
  blocks.insert(blocks.end(), more);
  return blocks;
}

/// The knots that a factor touches, as a sorted list of distinct global knot indices; each time
/// of the factor uses the N consecutive knots of its segment. Used for factors at two times
/// (visual, relative pose) whose segments may share knots (Ceres forbids a block twice).
class KnotUnion {
 public:
  KnotUnion() = default;
  explicit KnotUnion(const std::vector<int64_t>& segments) {
    for (int64_t s : segments) {
      for (int m = 0; m < kOrder; ++m) knots_.push_back(s + m);
    }
    std::sort(knots_.begin(), knots_.end());
    knots_.erase(std::unique(knots_.begin(), knots_.end()), knots_.end());
  }
  int Size() const { return static_cast<int>(knots_.size()); }
  const std::vector<int64_t>& Knots() const { return knots_; }
  /// Position of knot s + m in the union.
  int Local(int64_t segment, int m) const {
    return static_cast<int>(std::lower_bound(knots_.begin(), knots_.end(), segment + m) - knots_.begin());
  }

 private:
  std::vector<int64_t> knots_;
};

/// Where a measurement time falls on the knot grid: segment s (knots s .. s+3) and its time
/// relative to knot time s, in ns (double, so a time offset keeps sub-ns resolution).
struct SplineTime {
  int64_t segment = 0;
  double rel_ns = 0.0;
  /// u at this time plus an offset (s). Values outside [0, 1] extrapolate the segment's
  /// polynomial, which stays smooth while a time offset moves the time slightly out of it.
  double U(double offset_s, double dt_ns) const { return (rel_ns + offset_s * 1e9) / dt_ns; }
};

}  // namespace clic::factor
