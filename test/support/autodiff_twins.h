#pragma once
/// Automatic-differentiation twins of the analytic factors, for tests and the benchmark only
/// (production code uses the analytic Jacobians). Each twin evaluates the same residual with the
/// templated spline, so Ceres' Jets differentiate it; the same parameter blocks, in the same order.
#include <ceres/autodiff_cost_function.h>
#include <ceres/dynamic_autodiff_cost_function.h>
#include <ceres/rotation.h>

#include "clic/factor/factor_common.h"
#include "clic/spline/rd_segment.h"
#include "clic/spline/so3_segment.h"

namespace clic::test {

constexpr int kN = factor::kOrder;

template <typename T>
Eigen::Matrix<T, 3, 1> RotateByQuat(const T* q_xyzw, const Eigen::Matrix<T, 3, 1>& v) {
  return Eigen::Map<const Eigen::Quaternion<T>>(q_xyzw) * v;
}

/// LiDAR point-to-plane.
struct LidarPlaneTwin {
  Eigen::Vector3d p_l, n;
  double d, u, inv_dt, w;
  template <typename T>
  bool operator()(const T* r0, const T* r1, const T* r2, const T* r3, const T* p0, const T* p1, const T* p2,
                  const T* p3, const T* q_il, const T* t_il, T* residual) const {
    const T* rk[kN] = {r0, r1, r2, r3};
    const T* pk[kN] = {p0, p1, p2, p3};
    const spline::So3Segment<kN, T> rot(rk, T(u), inv_dt);
    const spline::RdSegment<kN, T> pos(pk, T(u), inv_dt);
    const Eigen::Matrix<T, 3, 1> p_i = RotateByQuat(q_il, p_l.cast<T>().eval()) + Eigen::Map<const Eigen::Matrix<T, 3, 1>>(t_il);
    const Eigen::Matrix<T, 3, 1> p_g = rot.Rotation() * p_i + pos.Position();
    residual[0] = T(w) * (n.cast<T>().dot(p_g) + T(d));
    return true;
  }
  static ceres::CostFunction* Create(const LidarPlaneTwin& f) {
    return new ceres::AutoDiffCostFunction<LidarPlaneTwin, 1, 4, 4, 4, 4, 3, 3, 3, 3, 4, 3>(new LidarPlaneTwin(f));
  }
};

/// Raw IMU with the time offset.
struct ImuTwin {
  factor::SplineTime time;
  double dt_ns;
  Eigen::Vector3d gyro, accel, gravity;
  double w_g, w_a;
  template <typename T>
  bool operator()(const T* r0, const T* r1, const T* r2, const T* r3, const T* p0, const T* p1, const T* p2,
                  const T* p3, const T* bg, const T* ba, const T* t_i, const T* tilt, T* residual) const {
    const T* rk[kN] = {r0, r1, r2, r3};
    const T* pk[kN] = {p0, p1, p2, p3};
    const T u = (T(time.rel_ns) + t_i[0] * 1e9) / dt_ns;
    const spline::So3Segment<kN, T> rot(rk, u, 1e9 / dt_ns);
    const spline::RdSegment<kN, T> pos(pk, u, 1e9 / dt_ns);
    const Eigen::Matrix<T, 3, 1> w = rot.AngularVelocity();
    const T phi[3] = {tilt[0], tilt[1], T(0)};
    const T g0[3] = {T(gravity[0]), T(gravity[1]), T(gravity[2])};
    Eigen::Matrix<T, 3, 1> g;
    ceres::AngleAxisRotatePoint(phi, g0, g.data());
    const Eigen::Matrix<T, 3, 1> f = rot.Rotation().conjugate() * (pos.Acceleration() - g);
    for (int k = 0; k < 3; ++k) {
      residual[k] = T(w_g) * (w[k] + bg[k] - T(gyro[k]));
      residual[3 + k] = T(w_a) * (f[k] + ba[k] - T(accel[k]));
    }
    return true;
  }
  static ceres::CostFunction* Create(const ImuTwin& f) {
    return new ceres::AutoDiffCostFunction<ImuTwin, 6, 4, 4, 4, 4, 3, 3, 3, 3, 3, 3, 1, 2>(new ImuTwin(f));
  }
};

/// Reprojection with a pinhole-radtan camera, anchor and target in disjoint segments (8 knots).
struct ReprojectionTwin {
  factor::SplineTime anchor, target;
  double dt_ns;
  Eigen::Vector3d f_a;
  Eigen::Vector2d z_b;
  double fx, fy, cx, cy, k1, k2, p1, p2, w;
  static constexpr int kKnots = 2 * kN;
  template <typename T>
  bool operator()(T const* const* x, T* residual) const {
    const T t_c = x[2 * kKnots + 3][0];
    auto pose = [&](const factor::SplineTime& t, int first, Eigen::Quaternion<T>* q, Eigen::Matrix<T, 3, 1>* p) {
      const T* rk[kN] = {x[first], x[first + 1], x[first + 2], x[first + 3]};
      const T* pk[kN] = {x[kKnots + first], x[kKnots + first + 1], x[kKnots + first + 2], x[kKnots + first + 3]};
      const T u = (T(t.rel_ns) + t_c * 1e9) / dt_ns;
      *q = spline::So3Segment<kN, T>(rk, u, 1e9 / dt_ns).Rotation();
      *p = spline::RdSegment<kN, T>(pk, u, 1e9 / dt_ns).Position();
    };
    Eigen::Quaternion<T> qa, qb;
    Eigen::Matrix<T, 3, 1> pa, pb;
    pose(anchor, 0, &qa, &pa);
    pose(target, kN, &qb, &pb);
    const Eigen::Map<const Eigen::Quaternion<T>> q_ic(x[2 * kKnots]);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> t_ic(x[2 * kKnots + 1]);
    const T rho = x[2 * kKnots + 2][0];
    const Eigen::Matrix<T, 3, 1> x_g = qa * (q_ic * (f_a.cast<T>() / rho) + t_ic) + pa;
    const Eigen::Matrix<T, 3, 1> x_c = q_ic.conjugate() * (qb.conjugate() * (x_g - pb) - t_ic);
    const T xn = x_c[0] / x_c[2], yn = x_c[1] / x_c[2];
    const T r2 = xn * xn + yn * yn, radial = T(1) + r2 * (T(k1) + r2 * T(k2));
    const T xd = xn * radial + T(2 * p1) * xn * yn + T(p2) * (r2 + T(2) * xn * xn);
    const T yd = yn * radial + T(p1) * (r2 + T(2) * yn * yn) + T(2 * p2) * xn * yn;
    residual[0] = T(w) * (T(fx) * xd + T(cx) - T(z_b[0]));
    residual[1] = T(w) * (T(fy) * yd + T(cy) - T(z_b[1]));
    return true;
  }
  static ceres::CostFunction* Create(const ReprojectionTwin& f) {
    auto* cost = new ceres::DynamicAutoDiffCostFunction<ReprojectionTwin, 8>(new ReprojectionTwin(f));
    for (int k = 0; k < kKnots; ++k) cost->AddParameterBlock(4);
    for (int k = 0; k < kKnots; ++k) cost->AddParameterBlock(3);
    for (int size : {4, 3, 1, 1}) cost->AddParameterBlock(size);
    cost->SetNumResiduals(2);
    return cost;
  }
};

}  // namespace clic::test
