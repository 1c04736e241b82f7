#pragma once
/// Checks a ceres::CostFunction's analytic Jacobians against central differences taken in the
/// tangent space of each parameter block (quaternion blocks perturbed by So3Manifold::Plus, the
/// others additively), comparing d r / d delta = J_ambient * PlusJacobian.
#include <ceres/cost_function.h>
#include <gtest/gtest.h>

#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "clic/factor/factor_common.h"
#include "clic/factor/so3_manifold.h"

namespace clic::test {

struct JacobianCheck {
  double max_error = 0.0;  ///< max |analytic - numeric| / max(1, max |analytic| of the factor)
  std::string report;
};

inline Eigen::VectorXd EvaluateResiduals(const ceres::CostFunction& cost, const std::vector<double*>& params) {
  Eigen::VectorXd r(cost.num_residuals());
  EXPECT_TRUE(cost.Evaluate(params.data(), r.data(), nullptr));
  return r;
}

/// Compares analytic and numeric tangent Jacobians of every block.
inline JacobianCheck CheckJacobians(const ceres::CostFunction& cost, std::vector<double*> params,
                                    const std::set<const double*>& quaternions, double h = 1e-6) {
  const int rows = cost.num_residuals();
  const auto& sizes = cost.parameter_block_sizes();
  std::vector<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> J(params.size());
  std::vector<double*> J_ptr(params.size());
  for (size_t i = 0; i < params.size(); ++i) {
    J[i].resize(rows, sizes[i]);
    J_ptr[i] = J[i].data();
  }
  Eigen::VectorXd r(rows);
  JacobianCheck out;
  if (!cost.Evaluate(params.data(), r.data(), J_ptr.data())) {
    out.max_error = 1e300;
    out.report = "Evaluate failed";
    return out;
  }
  const So3Manifold manifold;
  std::ostringstream report;
  // Errors are relative to the largest derivative of the factor (>= 1): round-off in the numeric
  // differences scales with the residual, not with each block's own entries.
  double scale = 1.0;
  for (size_t i = 0; i < params.size(); ++i) scale = std::max(scale, J[i].cwiseAbs().maxCoeff());
  for (size_t i = 0; i < params.size(); ++i) {
    const bool quat = quaternions.count(params[i]) > 0;
    const int t = quat ? 3 : sizes[i];
    Eigen::MatrixXd analytic = J[i];
    if (quat) analytic = analytic * factor::QuatPlusJacobian(Eigen::Quaterniond(Eigen::Map<Eigen::Quaterniond>(params[i])));
    Eigen::MatrixXd numeric(rows, t);
    std::vector<double> saved(params[i], params[i] + sizes[i]);
    for (int k = 0; k < t; ++k) {
      Eigen::VectorXd rk[2];
      for (int s = 0; s < 2; ++s) {
        const double step = s == 0 ? h : -h;
        if (quat) {
          const Eigen::Vector3d d = Eigen::Vector3d::Unit(k) * step;
          manifold.Plus(saved.data(), d.data(), params[i]);
        } else {
          std::copy(saved.begin(), saved.end(), params[i]);
          params[i][k] += step;
        }
        rk[s] = EvaluateResiduals(cost, params);
      }
      std::copy(saved.begin(), saved.end(), params[i]);
      numeric.col(k) = (rk[0] - rk[1]) / (2.0 * h);
    }
    const double err = (analytic - numeric).cwiseAbs().maxCoeff() / scale;
    if (err > out.max_error) out.max_error = err;
    if (err > 1e-6) report << "block " << i << " error " << err << "\nanalytic\n" << analytic << "\nnumeric\n" << numeric << "\n";
  }
  out.report = report.str();
  return out;
}

}  // namespace clic::test
