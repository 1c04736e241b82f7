#include "clic/loop/pose_graph.h"

#include <ceres/problem.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "clic/factor/so3_manifold.h"
#include "sparse_lm.h"

namespace clic::loop {
namespace {

/// The first problem with the input, or an empty string.
std::string CheckInput(size_t num_poses, const std::vector<PoseGraphEdge>& edges, const std::vector<int>& fixed) {
  if (num_poses == 0) return "empty pose graph";
  const auto valid = [num_poses](int k) { return k >= 0 && static_cast<size_t>(k) < num_poses; };
  for (const PoseGraphEdge& e : edges) {
    if (!valid(e.i) || !valid(e.j)) {
      return "edge " + std::to_string(e.i) + " -> " + std::to_string(e.j) + " out of range (" +
             std::to_string(num_poses) + " poses)";
    }
    if (e.i == e.j) return "edge from pose " + std::to_string(e.i) + " to itself";
  }
  for (int k : fixed) {
    if (!valid(k)) return "fixed pose " + std::to_string(k) + " out of range";
  }
  return "";
}

}  // namespace

bool OptimizePoseGraph(std::vector<spline::Pose>* poses, const std::vector<PoseGraphEdge>& edges,
                       const std::vector<int>& fixed, PoseGraphSummary* summary, const PoseGraphOptions& options) {
  PoseGraphSummary local;
  PoseGraphSummary& out = summary ? *summary : local;
  out = PoseGraphSummary();
  out.message = CheckInput(poses->size(), edges, fixed);
  if (!out.message.empty()) return false;
  ceres::LossFunction* raw_loss = nullptr;
  if (!factor::MakeLoss(options.loop_loss, &raw_loss, &out.message)) return false;
  const std::unique_ptr<ceres::LossFunction> loop_loss(raw_loss);
  const std::unique_ptr<So3Manifold> so3 = std::make_unique<So3Manifold>();

  std::vector<spline::Pose> work = *poses;  // *poses stays untouched if the solve fails
  ceres::Problem::Options po;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  for (const PoseGraphEdge& e : edges) {
    spline::Pose& a = work[static_cast<size_t>(e.i)];
    spline::Pose& b = work[static_cast<size_t>(e.j)];
    problem.AddResidualBlock(new factor::PoseGraphEdgeFactor(e.dq, e.dp, e.sqrt_info), e.is_loop ? loop_loss.get() : nullptr,
                             factor::PoseGraphEdgeFactor::Blocks(a.q_w_b.coeffs().data(), a.p_w_b.data(),
                                                                 b.q_w_b.coeffs().data(), b.p_w_b.data()));
  }
  for (spline::Pose& pose : work) {
    if (problem.HasParameterBlock(pose.q_w_b.coeffs().data())) problem.SetManifold(pose.q_w_b.coeffs().data(), so3.get());
  }
  // The gauge: without held poses the graph floats (LM would only damp it).
  const std::vector<int> held = fixed.empty() ? std::vector<int>{0} : fixed;
  for (int k : held) {
    spline::Pose& pose = work[static_cast<size_t>(k)];
    if (!problem.HasParameterBlock(pose.q_w_b.coeffs().data())) continue;
    problem.SetParameterBlockConstant(pose.q_w_b.coeffs().data());
    problem.SetParameterBlockConstant(pose.p_w_b.data());
  }

  // A chain with a few loops: its normal equations are sparse (banded plus the loop blocks).
  if (!SolveSparseLm(&problem, options.max_iterations, options.function_tolerance, options.threads, &out)) return false;
  for (spline::Pose& pose : work) pose.q_w_b.normalize();
  *poses = std::move(work);
  return true;
}

Matrix6d SqrtInfoFromSigmas(double rotation_sigma, double translation_sigma) {
  Matrix6d L = Matrix6d::Zero();
  L.diagonal().head<3>().setConstant(1.0 / rotation_sigma);
  L.diagonal().tail<3>().setConstant(1.0 / translation_sigma);
  return L;
}

PoseGraphEdge MakeEdge(int i, int j, const spline::Pose& T_w_i, const spline::Pose& T_w_j, const Matrix6d& sqrt_info) {
  PoseGraphEdge e;
  e.i = i;
  e.j = j;
  e.dq = (T_w_i.q_w_b.conjugate() * T_w_j.q_w_b).normalized();
  e.dp = T_w_i.q_w_b.conjugate() * (T_w_j.p_w_b - T_w_i.p_w_b);
  e.sqrt_info = sqrt_info;
  return e;
}

std::vector<PoseGraphEdge> OdometryEdges(const std::vector<spline::Pose>& poses, const OdometryEdgeOptions& options) {
  std::vector<PoseGraphEdge> edges;
  for (size_t k = 0; k + 1 < poses.size(); ++k) {
    double scale = 1.0;
    if (options.scale_with_distance) {
      const double d = (poses[k + 1].p_w_b - poses[k].p_w_b).norm();
      scale = std::sqrt(std::max(d, options.min_distance_m));
    }
    const Matrix6d L = SqrtInfoFromSigmas(options.rotation_sigma * scale, options.translation_sigma * scale);
    edges.push_back(MakeEdge(static_cast<int>(k), static_cast<int>(k + 1), poses[k], poses[k + 1], L));
  }
  return edges;
}

}  // namespace clic::loop
