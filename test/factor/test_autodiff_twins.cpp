// The automatic-differentiation twins (test/ only; used by the benchmark) agree with the analytic
// factors: an independent check of every Jacobian through Ceres' Jets.
#include <gtest/gtest.h>

#include <memory>

#include "clic/factor/imu_factor.h"
#include "clic/factor/lidar_factor.h"
#include "clic/factor/visual_factor.h"
#include "support/autodiff_twins.h"
#include "support/random_state.h"

namespace clic::test {
namespace {

using Jacobians = std::vector<Eigen::MatrixXd>;

/// Tangent Jacobians (quaternion blocks through PlusJacobian) and residuals of a cost function.
Jacobians Tangent(const ceres::CostFunction& cost, const std::vector<double*>& params, const std::set<const double*>& quats,
                  Eigen::VectorXd* r) {
  const int rows = cost.num_residuals();
  std::vector<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> J(params.size());
  std::vector<double*> ptr;
  for (size_t i = 0; i < params.size(); ++i) {
    J[i].resize(rows, cost.parameter_block_sizes()[i]);
    ptr.push_back(J[i].data());
  }
  r->resize(rows);
  EXPECT_TRUE(cost.Evaluate(params.data(), r->data(), ptr.data()));
  Jacobians out;
  for (size_t i = 0; i < params.size(); ++i) {
    Eigen::MatrixXd Ji = J[i];
    if (quats.count(params[i])) Ji = Ji * factor::QuatPlusJacobian(Eigen::Quaterniond(Eigen::Map<Eigen::Quaterniond>(params[i])));
    out.push_back(Ji);
  }
  return out;
}

void ExpectSame(const ceres::CostFunction& a, const ceres::CostFunction& b, const std::vector<double*>& params,
                const std::set<const double*>& quats) {
  Eigen::VectorXd ra, rb;
  const Jacobians ja = Tangent(a, params, quats, &ra), jb = Tangent(b, params, quats, &rb);
  EXPECT_LT((ra - rb).norm(), 1e-9 * std::max(1.0, ra.norm()));
  double scale = 1.0;
  for (const auto& J : ja) scale = std::max(scale, J.cwiseAbs().maxCoeff());
  for (size_t i = 0; i < ja.size(); ++i) EXPECT_LT((ja[i] - jb[i]).cwiseAbs().maxCoeff() / scale, 1e-10) << "block " << i;
}

TEST(AutodiffTwins, LidarImuAndReprojectionAgreeWithTheAnalyticFactors) {
  std::mt19937 rng(131);
  for (RotationCase c : {RotationCase::kRandom, RotationCase::kZero, RotationCase::kNearPi}) {
    Knots k = RandomKnots(rng, 12, c);
    Eigen::Quaterniond q_x = RandomRotation(rng);
    Eigen::Vector3d t_x = RandomVector(rng, 0.2), bg = RandomVector(rng, 0.01), ba = RandomVector(rng, 0.1);
    double t_off = 3e-3;
    // LiDAR
    const LidarPlaneTwin lt{RandomVector(rng, 10.0), RandomVector(rng).normalized(), 2.0, 0.4, 33.3, 20.0};
    const factor::LidarPlaneFactor lf(lt.p_l, lt.n, lt.d, lt.u, lt.inv_dt, 1.0 / lt.w);
    std::unique_ptr<ceres::CostFunction> ltc(LidarPlaneTwin::Create(lt));
    std::vector<double*> params = k.Segment(0);
    std::set<const double*> quats(params.begin(), params.begin() + 4);
    params.push_back(q_x.coeffs().data());
    params.push_back(t_x.data());
    quats.insert(q_x.coeffs().data());
    ExpectSame(lf, *ltc, params, quats);
    // IMU
    const factor::ImuNoise noise = factor::ImuNoise::FromDensities(1e-3, 1e-2, 400.0);
    const ImuTwin it{{0, 0.6 * 3e7}, 3e7, RandomVector(rng), RandomVector(rng, 9.0), Eigen::Vector3d(0, 0, -9.81),
                     1.0 / noise.gyro_sigma, 1.0 / noise.accel_sigma};
    const factor::ImuFactor imf(it.time, it.dt_ns, it.gyro, it.accel, it.gravity, noise);
    std::unique_ptr<ceres::CostFunction> itc(ImuTwin::Create(it));
    params = k.Segment(0);
    params.push_back(bg.data());
    params.push_back(ba.data());
    params.push_back(&t_off);
    Eigen::Vector2d tilt(0.04, -0.03);
    params.push_back(tilt.data());
    ExpectSame(imf, *itc, params, std::set<const double*>(params.begin(), params.begin() + 4));
  }
}

TEST(AutodiffTwins, ReprojectionTwinAgreesWithTheAnalyticFactor) {
  std::mt19937 rng(132);
  Knots k = RandomKnots(rng, 12, RotationCase::kZero);  // slow, level: the landmark stays in view
  for (auto& p : k.p) p *= 0.05;
  const ReprojectionTwin rt{{1, 0.3 * 3e7}, {6, 0.8 * 3e7}, 3e7, Eigen::Vector3d(0.1, -0.05, 1.0).normalized(),
                            Eigen::Vector2d(300.0, 200.0), 431.3, 432.8, 354.9, 232.6, -0.3, 0.09, 3e-5, 9e-5, 1.0 / 1.5};
  std::string error;
  auto cam = std::shared_ptr<const visual::CameraModel>(visual::MakeCameraModel(
      {"pinhole-radtan", 752, 480, {rt.fx, rt.fy, rt.cx, rt.cy, rt.k1, rt.k2, rt.p1, rt.p2}}, &error));
  const factor::ReprojectionFactor vf(rt.anchor, rt.target, rt.dt_ns, rt.f_a, rt.z_b, cam, 1.5);
  std::unique_ptr<ceres::CostFunction> vtc(ReprojectionTwin::Create(rt));
  Eigen::Quaterniond q_ic = so3::Exp(Eigen::Vector3d(0.01, -0.02, 0.03));
  Eigen::Vector3d t_ic(0.05, -0.1, 0.02);
  double rho = 0.25, t_c = 2e-3;
  std::vector<double*> params;
  for (int64_t knot : vf.Knots()) params.push_back(k.q[knot].coeffs().data());
  for (int64_t knot : vf.Knots()) params.push_back(k.p[knot].data());
  std::set<const double*> quats(params.begin(), params.end() - 8);
  params.push_back(q_ic.coeffs().data());
  quats.insert(q_ic.coeffs().data());
  params.push_back(t_ic.data());
  params.push_back(&rho);
  params.push_back(&t_c);
  ASSERT_EQ(vf.Knots().size(), 8u);
  ExpectSame(vf, *vtc, params, quats);
}

}  // namespace
}  // namespace clic::test
