#pragma once
/// Evaluation of one segment of a uniform cumulative B-spline on SO(3) (paper Eq. 3, 4, 8, 10) with
/// analytic Jacobians with respect to its N control points, by the recursive scheme of Sommer et
/// al., "Efficient Derivative Computation for Cumulative B-Splines on Lie Groups" (CVPR 2020).
///
/// Notation (segment s, knots R_0 .. R_{N-1} = R_s .. R_{s+N-1}, j = 1 .. N-1):
///   d_j = Log(R_{j-1}^-1 R_j),  A_j = Exp(lambda_j d_j),  R(t) = R_0 A_1 ... A_{N-1}        (Eq. 3-4)
///   body angular velocity     w_(1) = 0,  w_(j+1) = A_j^T w_(j) + dlambda_j d_j             (Eq. 10)
///   body angular acceleration a_(1) = 0,  a_(j+1) = A_j^T a_(j) + ddlambda_j d_j
///                                                        + dlambda_j w_(j+1) x d_j
/// Jacobians are with respect to right perturbations R_m <- R_m Exp(delta_m); for the rotation the
/// output is perturbed on the right too: R(t) <- R(t) Exp(eps). With P_j = A_{j+1} ... A_{N-1}:
///   d eps / d d_j = P_j^T Jr(lambda_j d_j) lambda_j,        d eps / d R_0 (direct) = P_0^T
///   d w   / d d_j = P_j^T (dlambda_j I + [A_j^T w_(j)]x lambda_j Jr(lambda_j d_j))
///   d a   / d d_j : the pair (dw, da) is started at stage j and carried through stages m > j by
///                   dw <- A_m^T dw,  da <- A_m^T da - dlambda_m [d_m]x A_m^T dw
/// and the chain through d_j (Eq. 27-28):  d d_j/d delta_j = Jr^-1(d_j),  d d_j/d delta_{j-1} = -Jl^-1(d_j).
#include <array>

#include "clic/lie/so3.h"
#include "clic/spline/basis.h"

namespace clic::spline {

/// d value / d delta_{start_index + m} = d_knot[m] (3x3 each).
template <int N, typename T = double>
struct So3Jacobian {
  int64_t start_index = 0;
  std::array<Eigen::Matrix<T, 3, 3>, N> d_knot;
};

template <int N, typename T = double>
class So3Segment {
 public:
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  using Mat3 = Eigen::Matrix<T, 3, 3>;
  using Quat = Eigen::Quaternion<T>;
  using Jacobian = So3Jacobian<N, T>;

  /// knots[m] points at the quaternion coefficients (x y z w) of control point s+m.
  So3Segment(const T* const* knots, const T& u, double inv_dt) {
    r0_ = Eigen::Map<const Quat>(knots[0]);
    lambda_ = Basis<N>::CumulativeWeights(u, 0, inv_dt);
    dlambda_ = Basis<N>::CumulativeWeights(u, 1, inv_dt);
    ddlambda_ = Basis<N>::CumulativeWeights(u, 2, inv_dt);
    for (int j = 1; j < N; ++j) {
      const Eigen::Map<const Quat> prev(knots[j - 1]);
      const Eigen::Map<const Quat> next(knots[j]);
      d_[j] = so3::Log(Quat(prev.conjugate() * next));
      a_[j] = so3::Exp((lambda_(j) * d_[j]).eval());
      a_mat_[j] = a_[j].toRotationMatrix();
    }
  }

  /// R(t), Eq. (4).
  Quat Rotation(Jacobian* J = nullptr) const {
    Quat r = r0_;
    for (int j = 1; j < N; ++j) r = r * a_[j];
    if (J) {
      std::array<Mat3, N> d_dj;  // index 1 .. N-1
      Mat3 p_t = Mat3::Identity();  // P_j^T, built from the back
      for (int j = N - 1; j >= 1; --j) {
        d_dj[j] = lambda_(j) * p_t * so3::RightJacobian((lambda_(j) * d_[j]).eval());
        p_t = p_t * a_mat_[j].transpose();
      }
      ChainToKnots(p_t, d_dj, J);  // p_t is now P_0^T
    }
    return r;
  }

  /// Body angular velocity w(t) = R^T(t) dR/dt, Eq. (10).
  Vec3 AngularVelocity(Jacobian* J = nullptr) const {
    std::array<Vec3, N + 1> w;
    Forward(&w, nullptr);
    if (J) {
      std::array<Mat3, N> d_dj;
      Mat3 p_t = Mat3::Identity();
      for (int j = N - 1; j >= 1; --j) {
        const Vec3 rotated = a_mat_[j].transpose() * w[j];
        d_dj[j] = p_t * (dlambda_(j) * Mat3::Identity() +
                         so3::Hat(rotated) * lambda_(j) * so3::RightJacobian((lambda_(j) * d_[j]).eval()));
        p_t = p_t * a_mat_[j].transpose();
      }
      ChainToKnots(Mat3::Zero(), d_dj, J);
    }
    return w[N];
  }

  /// Body angular acceleration dw/dt.
  Vec3 AngularAcceleration(Jacobian* J = nullptr) const {
    std::array<Vec3, N + 1> w, a;
    Forward(&w, &a);
    if (J) {
      std::array<Mat3, N> d_dj;
      for (int j = 1; j < N; ++j) {
        const Mat3 jr = lambda_(j) * so3::RightJacobian((lambda_(j) * d_[j]).eval());
        const Mat3 a_t = a_mat_[j].transpose();
        Mat3 dw = dlambda_(j) * Mat3::Identity() + so3::Hat((a_t * w[j]).eval()) * jr;
        Mat3 da = so3::Hat((a_t * a[j]).eval()) * jr + ddlambda_(j) * Mat3::Identity() -
                  dlambda_(j) * so3::Hat(d_[j]) * dw + dlambda_(j) * so3::Hat(w[j + 1]);
        for (int m = j + 1; m < N; ++m) {
          const Mat3 am_t = a_mat_[m].transpose();
          dw = (am_t * dw).eval();
          da = (am_t * da - dlambda_(m) * so3::Hat(d_[m]) * dw).eval();
        }
        d_dj[j] = da;
      }
      ChainToKnots(Mat3::Zero(), d_dj, J);
    }
    return a[N];
  }

  /// Rotation, angular velocity and acceleration at once (values only), sharing the recursion.
  void Values(Quat* rotation, Vec3* angular_velocity, Vec3* angular_acceleration) const {
    std::array<Vec3, N + 1> w, a;
    Forward(&w, &a);
    if (rotation) *rotation = Rotation();
    if (angular_velocity) *angular_velocity = w[N];
    if (angular_acceleration) *angular_acceleration = a[N];
  }

 private:
  /// The forward recursions for w_(j) and a_(j), j = 1 .. N (a may be null).
  void Forward(std::array<Vec3, N + 1>* w, std::array<Vec3, N + 1>* a) const {
    (*w)[1].setZero();
    if (a) (*a)[1].setZero();
    for (int j = 1; j < N; ++j) {
      const Mat3 a_t = a_mat_[j].transpose();
      (*w)[j + 1] = a_t * (*w)[j] + dlambda_(j) * d_[j];
      if (a) {
        (*a)[j + 1] = a_t * (*a)[j] + ddlambda_(j) * d_[j] + dlambda_(j) * (*w)[j + 1].cross(d_[j]);
      }
    }
  }

  /// Eq. (27-28): from d f/d R_0 (direct) and d f/d d_j to d f/d delta_m for the N knots.
  void ChainToKnots(const Mat3& d_r0, const std::array<Mat3, N>& d_dj, Jacobian* J) const {
    for (int m = 0; m < N; ++m) J->d_knot[m].setZero();
    J->d_knot[0] = d_r0;
    for (int j = 1; j < N; ++j) {
      const Mat3 jr_inv = so3::RightJacobianInverse(d_[j]);
      J->d_knot[j] += d_dj[j] * jr_inv;
      J->d_knot[j - 1] -= d_dj[j] * (jr_inv - so3::Hat(d_[j]));  // Jl^-1 = Jr^-1 - hat(d)
    }
  }

  Quat r0_;
  std::array<Vec3, N> d_;       // index 1 .. N-1
  std::array<Quat, N> a_;       // index 1 .. N-1
  std::array<Mat3, N> a_mat_;   // index 1 .. N-1
  Eigen::Matrix<T, N, 1> lambda_, dlambda_, ddlambda_;
};

}  // namespace clic::spline
