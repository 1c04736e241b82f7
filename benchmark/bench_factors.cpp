// Evaluate() with Jacobians, analytic factors against their automatic-differentiation twins
// (test/support/autodiff_twins.h): ns per call and the ratio. The paper's reason for analytic
// Jacobians.   clic_bench_factors [--calls N] [--repetitions R]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <memory>
#include <string>

#include "clic/factor/imu_factor.h"
#include "clic/factor/lidar_factor.h"
#include "clic/factor/visual_factor.h"
#include "support/autodiff_twins.h"
#include "support/random_state.h"

namespace {

using clic::test::Knots;

/// Parameter and Jacobian storage for repeated Evaluate calls.
struct Call {
  std::vector<double*> params;
  std::vector<std::vector<double>> jac;
  std::vector<double*> jac_ptr;
  std::vector<double> residuals;
  void Prepare(const ceres::CostFunction& cost) {
    residuals.resize(cost.num_residuals());
    jac.clear();
    jac_ptr.clear();
    for (int size : cost.parameter_block_sizes()) jac.emplace_back(static_cast<size_t>(size) * cost.num_residuals());
    for (auto& j : jac) jac_ptr.push_back(j.data());
  }
};

/// Median ns per Evaluate(with Jacobians) over repetitions of `calls` calls.
double NsPerCall(const ceres::CostFunction& cost, Call* call, int calls, int repetitions) {
  call->Prepare(cost);
  std::vector<double> runs;
  for (int r = 0; r < repetitions; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < calls; ++i) cost.Evaluate(call->params.data(), call->residuals.data(), call->jac_ptr.data());
    runs.push_back(std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count() / calls);
  }
  std::sort(runs.begin(), runs.end());
  return runs[runs.size() / 2];
}

struct Row {
  std::string name;
  double analytic_ns, autodiff_ns;
};

int IntArg(int argc, char** argv, const char* name, int fallback) {
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::strcmp(argv[i], name) == 0) return std::atoi(argv[i + 1]);
  }
  return fallback;
}

}  // namespace

int main(int argc, char** argv) {
  const int calls = IntArg(argc, argv, "--calls", 20000), reps = IntArg(argc, argv, "--repetitions", 7);
  std::mt19937 rng(7);
  Knots k = clic::test::RandomKnots(rng, 12, clic::test::RotationCase::kRandom);
  for (auto& p : k.p) p *= 0.05;
  Eigen::Quaterniond q_x = clic::so3::Exp(Eigen::Vector3d(0.01, -0.02, 0.03));
  Eigen::Vector3d t_x(0.05, -0.1, 0.02), bg(0.001, 0.002, -0.001), ba(0.02, -0.01, 0.03);
  double t_off = 2e-3, rho = 0.25;
  std::vector<Row> rows;
  {  // LiDAR point-to-plane
    const clic::test::LidarPlaneTwin t{Eigen::Vector3d(5, -2, 1), Eigen::Vector3d(0, 0.6, 0.8), 2.0, 0.4, 33.3, 20.0};
    const clic::factor::LidarPlaneFactor a(t.p_l, t.n, t.d, t.u, t.inv_dt, 0.05);
    std::unique_ptr<ceres::CostFunction> ad(clic::test::LidarPlaneTwin::Create(t));
    Call c;
    c.params = k.Segment(0);
    c.params.push_back(q_x.coeffs().data());
    c.params.push_back(t_x.data());
    rows.push_back({"LiDAR point-to-plane (1 x 10 blocks)", NsPerCall(a, &c, calls, reps), NsPerCall(*ad, &c, calls, reps)});
  }
  {  // IMU
    Eigen::Vector2d tilt(0.01, -0.02);
    const auto noise = clic::factor::ImuNoise::FromDensities(1e-3, 1e-2, 400.0);
    const clic::test::ImuTwin t{{0, 0.6 * 3e7}, 3e7, Eigen::Vector3d(0.1, 0.2, 0.3), Eigen::Vector3d(0.1, 0.2, 9.8),
                                Eigen::Vector3d(0, 0, -9.81), 1.0 / noise.gyro_sigma, 1.0 / noise.accel_sigma};
    const clic::factor::ImuFactor a(t.time, t.dt_ns, t.gyro, t.accel, t.gravity, noise);
    std::unique_ptr<ceres::CostFunction> ad(clic::test::ImuTwin::Create(t));
    Call c;
    c.params = k.Segment(0);
    c.params.push_back(bg.data());
    c.params.push_back(ba.data());
    c.params.push_back(&t_off);
    c.params.push_back(tilt.data());
    rows.push_back({"IMU with t_I and gravity tilt (6 x 12 blocks)", NsPerCall(a, &c, calls, reps), NsPerCall(*ad, &c, calls, reps)});
  }
  {  // Reprojection, anchor and target 5 segments apart (8 + 8 knot blocks)
    const clic::test::ReprojectionTwin t{{1, 0.3 * 3e7}, {6, 0.8 * 3e7}, 3e7, Eigen::Vector3d(0.1, -0.05, 1.0).normalized(),
                                         Eigen::Vector2d(300, 200), 431.3, 432.8, 354.9, 232.6, -0.3, 0.09, 3e-5, 9e-5, 1 / 1.5};
    std::string error;
    auto cam = std::shared_ptr<const clic::visual::CameraModel>(clic::visual::MakeCameraModel(
        {"pinhole-radtan", 752, 480, {t.fx, t.fy, t.cx, t.cy, t.k1, t.k2, t.p1, t.p2}}, &error));
    const clic::factor::ReprojectionFactor a(t.anchor, t.target, t.dt_ns, t.f_a, t.z_b, cam, 1.5);
    std::unique_ptr<ceres::CostFunction> ad(clic::test::ReprojectionTwin::Create(t));
    Call c;
    for (int64_t knot : a.Knots()) c.params.push_back(k.q[knot].coeffs().data());
    for (int64_t knot : a.Knots()) c.params.push_back(k.p[knot].data());
    for (double* p : {q_x.coeffs().data(), t_x.data(), &rho, &t_off}) c.params.push_back(p);
    rows.push_back({"reprojection with t_C (2 x 20 blocks)", NsPerCall(a, &c, calls, reps), NsPerCall(*ad, &c, calls, reps)});
  }
  std::printf("Evaluate() with Jacobians, median of %d x %d calls, ns per call\n", reps, calls);
  std::printf("%-40s %12s %12s %10s\n", "factor", "analytic", "autodiff", "speed-up");
  for (const Row& r : rows) {
    std::printf("%-40s %12.0f %12.0f %9.1fx\n", r.name.c_str(), r.analytic_ns, r.autodiff_ns, r.autodiff_ns / r.analytic_ns);
  }
  std::printf("(autodiff: ceres::AutoDiffCostFunction for LiDAR and IMU, DynamicAutoDiffCostFunction with stride 8 for "
              "the reprojection)\n");
  return 0;
}
