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

/// The part of a segment that depends only on its knots: R_0, the differences d_j and (for
/// Jacobians) Jr^-1(d_j). Compute it once to evaluate many times in the same segment.
template <int N, typename T = double>
struct So3SegmentKnots {
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  using Mat3 = Eigen::Matrix<T, 3, 3>;
  using Quat = Eigen::Quaternion<T>;
  Quat r0;
  std::array<Vec3, N> d;         ///< index 1 .. N-1
  std::array<Mat3, N> jr_inv;    ///< index 1 .. N-1, valid if with_jacobians
  bool with_jacobians = false;

  So3SegmentKnots() = default;
  So3SegmentKnots(const T* const* knots, bool jacobians) {
    r0 = Eigen::Map<const Quat>(knots[0]);
    for (int j = 1; j < N; ++j) {
      const Eigen::Map<const Quat> prev(knots[j - 1]);
      const Eigen::Map<const Quat> next(knots[j]);
      d[j] = so3::Log(Quat(prev.conjugate() * next));
      if (jacobians) jr_inv[j] = so3::RightJacobianInverse(d[j]);
    }
    with_jacobians = jacobians;
  }
};

template <int N, typename T = double>
class So3Segment {
 public:
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  using Mat3 = Eigen::Matrix<T, 3, 3>;
  using Quat = Eigen::Quaternion<T>;
  using Jacobian = So3Jacobian<N, T>;

  /// knots[m] points at the quaternion coefficients (x y z w) of control point s+m.
  So3Segment(const T* const* knots, const T& u, double inv_dt) : So3Segment(So3SegmentKnots<N, T>(knots, false), u, inv_dt) {}

  /// From precomputed knot differences (shared by many evaluations in one segment).
  So3Segment(const So3SegmentKnots<N, T>& knots, const T& u, double inv_dt) : k_(knots) {
    lambda_ = Basis<N>::CumulativeWeights(u, 0, inv_dt);
    dlambda_ = Basis<N>::CumulativeWeights(u, 1, inv_dt);
    ddlambda_ = Basis<N>::CumulativeWeights(u, 2, inv_dt);
    for (int j = 1; j < N; ++j) {
      a_[j] = so3::Exp((lambda_(j) * k_.d[j]).eval());
      a_mat_[j] = a_[j].toRotationMatrix();
    }
  }

  /// R(t), Eq. (4).
  Quat Rotation(Jacobian* J = nullptr) const {
    Quat r = k_.r0;
    for (int j = 1; j < N; ++j) r = r * a_[j];
    if (J) {
      std::array<Mat3, N> d_dj;  // index 1 .. N-1
      Mat3 p_t = Mat3::Identity();  // P_j^T, built from the back
      for (int j = N - 1; j >= 1; --j) {
        d_dj[j] = lambda_(j) * p_t * so3::RightJacobian((lambda_(j) * k_.d[j]).eval());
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
                         so3::Hat(rotated) * lambda_(j) * so3::RightJacobian((lambda_(j) * k_.d[j]).eval()));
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
        const Mat3 jr = lambda_(j) * so3::RightJacobian((lambda_(j) * k_.d[j]).eval());
        const Mat3 a_t = a_mat_[j].transpose();
        Mat3 dw = dlambda_(j) * Mat3::Identity() + so3::Hat((a_t * w[j]).eval()) * jr;
        Mat3 da = so3::Hat((a_t * a[j]).eval()) * jr + ddlambda_(j) * Mat3::Identity() -
                  dlambda_(j) * so3::Hat(k_.d[j]) * dw + dlambda_(j) * so3::Hat(w[j + 1]);
        for (int m = j + 1; m < N; ++m) {
          const Mat3 am_t = a_mat_[m].transpose();
          dw = (am_t * dw).eval();
          da = (am_t * da - dlambda_(m) * so3::Hat(k_.d[m]) * dw).eval();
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
      (*w)[j + 1] = a_t * (*w)[j] + dlambda_(j) * k_.d[j];
      if (a) {
        (*a)[j + 1] = a_t * (*a)[j] + ddlambda_(j) * k_.d[j] + dlambda_(j) * (*w)[j + 1].cross(k_.d[j]);
      }
    }
  }

  /// Eq. (27-28): from d f/d R_0 (direct) and d f/d d_j to d f/d delta_m for the N knots.
  void ChainToKnots(const Mat3& d_r0, const std::array<Mat3, N>& d_dj, Jacobian* J) const {
    for (int m = 0; m < N; ++m) J->d_knot[m].setZero();
    J->d_knot[0] = d_r0;
    for (int j = 1; j < N; ++j) {
      const Mat3 jr_inv = k_.with_jacobians ? k_.jr_inv[j] : so3::RightJacobianInverse(k_.d[j]);
      J->d_knot[j] += d_dj[j] * jr_inv;
      J->d_knot[j - 1] -= d_dj[j] * (jr_inv - so3::Hat(k_.d[j]));  // Jl^-1 = Jr^-1 - hat(d)
    }
  }

  So3SegmentKnots<N, T> k_;     // R_0, d_j (and Jr^-1(d_j))
  std::array<Quat, N> a_;       // index 1 .. N-1
  std::array<Mat3, N> a_mat_;   // index 1 .. N-1
  Eigen::Matrix<T, N, 1> lambda_, dlambda_, ddlambda_;
};

}  // namespace clic::spline
