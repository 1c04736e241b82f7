#pragma once
/// SO(3) on Eigen: rotations as unit quaternions (Eigen storage order x y z w), tangent vectors as
/// rotation vectors in R^3. Templated on the scalar so that ceres::Jet can flow through in tests.
///
/// Conventions (used by the spline and every factor):
///   Exp(phi)  = rotation by |phi| about phi/|phi|;   Log(Exp(phi)) = phi for |phi| <= pi.
///   Right perturbation:  R (+) delta = R * Exp(delta).
///   Exp(phi + d) ~= Exp(phi) * Exp(Jr(phi) d) ~= Exp(Jl(phi) d) * Exp(phi).
///   Log(Exp(phi) * Exp(d)) ~= phi + Jr^-1(phi) d;  Log(Exp(d) * Exp(phi)) ~= phi + Jl^-1(phi) d.
///   Jl(phi) = Jr(-phi) = Exp(phi) Jr(phi).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

namespace clic::so3 {

template <typename T>
using Vec3 = Eigen::Matrix<T, 3, 1>;
template <typename T>
using Mat3 = Eigen::Matrix<T, 3, 3>;
template <typename T>
using Quat = Eigen::Quaternion<T>;

/// Below this angle (rad) the closed forms are replaced by their Taylor series.
constexpr double kSmallAngle = 1e-5;

/// hat(v) w = v x w.
template <typename Derived>
Mat3<typename Derived::Scalar> Hat(const Eigen::MatrixBase<Derived>& v) {
  using T = typename Derived::Scalar;
  Mat3<T> m;
  m << T(0), -v(2), v(1),  //
      v(2), T(0), -v(0),   //
      -v(1), v(0), T(0);
  return m;
}

/// vee(hat(v)) = v; takes the skew part of a general matrix.
template <typename Derived>
Vec3<typename Derived::Scalar> Vee(const Eigen::MatrixBase<Derived>& m) {
  using T = typename Derived::Scalar;
  return Vec3<T>(T(0.5) * (m(2, 1) - m(1, 2)), T(0.5) * (m(0, 2) - m(2, 0)),
                 T(0.5) * (m(1, 0) - m(0, 1)));
}

/// Exp: rotation vector -> unit quaternion. Series for small angles.
template <typename Derived>
Quat<typename Derived::Scalar> Exp(const Eigen::MatrixBase<Derived>& phi) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  using T = typename Derived::Scalar;
  const T theta_sq = phi.squaredNorm();
  T w, k;  // q = (w, k * phi)
  if (theta_sq < T(kSmallAngle * kSmallAngle)) {
    w = T(1) - theta_sq / T(8);
    k = T(0.5) - theta_sq / T(48);
  } else {
    const T theta = sqrt(theta_sq);
    const T half = T(0.5) * theta;
    w = cos(half);
    k = sin(half) / theta;
  }
  return Quat<T>(w, k * phi(0), k * phi(1), k * phi(2));
}

/// Log: unit quaternion -> rotation vector with angle in [0, pi] (the shortest rotation; q and -q
/// give the same result). Stable near 0 (series) and near pi (atan2 of the vector and scalar parts).
template <typename T>
Vec3<T> Log(const Quat<T>& q_in) {
  using std::atan2;
  using std::sqrt;
  // q and -q are the same rotation: pick w >= 0 so that the angle lies in [0, pi].
  const T sign = q_in.w() < T(0) ? T(-1) : T(1);
  const T w = sign * q_in.w();
  const Vec3<T> v = sign * q_in.vec();
  const T n_sq = v.squaredNorm();
  T k;  // phi = k * v
  if (n_sq < T(kSmallAngle * kSmallAngle)) {
    // theta = 2 atan(n / w) ~= 2 (n / w - n^3 / (3 w^3)); k = theta / n. Here w ~= 1.
    k = T(2) / w - T(2) / T(3) * n_sq / (w * w * w);
  } else {
    const T n = sqrt(n_sq);
    k = T(2) * atan2(n, w) / n;
  }
  return k * v;
}

/// Right Jacobian Jr(phi) = I - (1 - cos t)/t^2 hat(phi) + (t - sin t)/t^3 hat(phi)^2.
/// (The cancellation in t - sin t only affects the hat^2 term, whose size t^2 hides it.)
template <typename Derived>
Mat3<typename Derived::Scalar> RightJacobian(const Eigen::MatrixBase<Derived>& phi) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  using T = typename Derived::Scalar;
  const T theta_sq = phi.squaredNorm();
  const Mat3<T> h = Hat(phi);
  T a, b;
  if (theta_sq < T(kSmallAngle * kSmallAngle)) {
    a = T(0.5) - theta_sq / T(24);
    b = T(1.0 / 6.0) - theta_sq / T(120);
  } else {
    const T theta = sqrt(theta_sq);
    const T s = sin(T(0.5) * theta);
    a = T(2) * s * s / theta_sq;  // (1 - cos t) / t^2 without cancellation
    b = (theta - sin(theta)) / (theta_sq * theta);
  }
  return Mat3<T>::Identity() - a * h + b * h * h;
}

/// Jr^-1(phi) = I + 1/2 hat(phi) + (1/t^2 - cot(t/2) / (2 t)) hat(phi)^2; finite up to t = pi
/// (and beyond, until 2 pi).
template <typename Derived>
Mat3<typename Derived::Scalar> RightJacobianInverse(const Eigen::MatrixBase<Derived>& phi) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  using T = typename Derived::Scalar;
  const T theta_sq = phi.squaredNorm();
  const Mat3<T> h = Hat(phi);
  T c;
  if (theta_sq < T(kSmallAngle * kSmallAngle)) {
    c = T(1.0 / 12.0) + theta_sq / T(720);
  } else {
    const T theta = sqrt(theta_sq);
    const T half = T(0.5) * theta;
    c = T(1) / theta_sq - cos(half) / (T(2) * theta * sin(half));
  }
  return Mat3<T>::Identity() + T(0.5) * h + c * h * h;
}

/// Jl(phi) = Jr(-phi).
template <typename Derived>
Mat3<typename Derived::Scalar> LeftJacobian(const Eigen::MatrixBase<Derived>& phi) {
  return RightJacobian(-phi);
}

/// Jl^-1(phi) = Jr^-1(-phi).
template <typename Derived>
Mat3<typename Derived::Scalar> LeftJacobianInverse(const Eigen::MatrixBase<Derived>& phi) {
  return RightJacobianInverse(-phi);
}

/// R (+) delta = R * Exp(delta), renormalized.
template <typename T, typename Derived>
Quat<T> Plus(const Quat<T>& q, const Eigen::MatrixBase<Derived>& delta) {
  return (q * Exp(delta)).normalized();
}

/// a (-) b = Log(b^-1 * a): the right-perturbation difference, shortest rotation.
template <typename T>
Vec3<T> Minus(const Quat<T>& a, const Quat<T>& b) {
  return Log(Quat<T>(b.conjugate() * a));
}

}  // namespace clic::so3
