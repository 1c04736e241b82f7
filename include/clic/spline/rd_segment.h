#pragma once
/// Evaluation of one segment of a uniform B-spline in R^3 (paper Eq. 1, 2, 6, 7).
///
/// value^(k)(t) = sum_m b^(k)_m(u) p_{s+m}, so the Jacobian of any derivative with respect to knot m
/// is the scalar b^(k)_m times the identity: the Jacobian struct stores the N scalars.
#include <array>

#include "clic/spline/basis.h"

namespace clic::spline {

/// d value / d knot_{start_index + m} = weight[m] * I_3.
template <int N, typename T = double>
struct RdJacobian {
  int64_t start_index = 0;
  std::array<T, N> weight{};
};

template <int N, typename T = double>
class RdSegment {
 public:
  using Vec3 = Eigen::Matrix<T, 3, 1>;

  /// knots[m] points at the 3 coordinates of control point s+m; u in [0, 1]; inv_dt in 1/s.
  RdSegment(const T* const* knots, const T& u, double inv_dt) : u_(u), inv_dt_(inv_dt) {
    for (int m = 0; m < N; ++m) knots_[m] = knots[m];
  }

  /// k-th time derivative: 0 position, 1 velocity, 2 acceleration, 3 jerk.
  /// J (optional) receives the weights; its start_index is left to the caller.
  Vec3 Evaluate(int k, RdJacobian<N, T>* J = nullptr) const {
    const Eigen::Matrix<T, N, 1> w = Basis<N>::Weights(u_, k, inv_dt_);
    Vec3 value = Vec3::Zero();
    for (int m = 0; m < N; ++m) value += w(m) * Eigen::Map<const Vec3>(knots_[m]);
    if (J) {
      for (int m = 0; m < N; ++m) J->weight[m] = w(m);
    }
    return value;
  }

  Vec3 Position(RdJacobian<N, T>* J = nullptr) const { return Evaluate(0, J); }
  Vec3 Velocity(RdJacobian<N, T>* J = nullptr) const { return Evaluate(1, J); }
  Vec3 Acceleration(RdJacobian<N, T>* J = nullptr) const { return Evaluate(2, J); }
  Vec3 Jerk(RdJacobian<N, T>* J = nullptr) const { return Evaluate(3, J); }

 private:
  std::array<const T*, N> knots_;
  T u_;
  double inv_dt_;
};

}  // namespace clic::spline
