#pragma once
// The loop closure's solves (a chain of keyscan poses, a band of spline knots): Levenberg-Marquardt
// on sparse normal equations, the outcome into a summary with the fields iterations,
// initial_cost, final_cost, solve_time_s, converged and message. Returns whether the solution is
// usable.
#include <ceres/problem.h>
#include <ceres/solver.h>

#include <algorithm>

namespace clic::loop {

template <typename Summary>
bool SolveSparseLm(ceres::Problem* problem, int max_iterations, double function_tolerance, int threads, Summary* out) {
  ceres::Solver::Options so;
  so.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  so.linear_solver_type =
      so.sparse_linear_algebra_library_type != ceres::NO_SPARSE ? ceres::SPARSE_NORMAL_CHOLESKY : ceres::DENSE_QR;
  so.max_num_iterations = max_iterations;
  so.function_tolerance = function_tolerance;
  so.num_threads = threads;
  ceres::Solver::Summary cs;
  ceres::Solve(so, problem, &cs);
  out->iterations = std::max(0, static_cast<int>(cs.iterations.size()) - 1);  // without the initial evaluation
  out->initial_cost = cs.initial_cost;
  out->final_cost = cs.final_cost;
  out->solve_time_s = cs.total_time_in_seconds;
  out->converged = cs.termination_type == ceres::CONVERGENCE;
  out->message = cs.message;
  return cs.IsSolutionUsable();
}

}  // namespace clic::loop
