#include "clic/loop/pose_graph.h"

#include <gtest/gtest.h>

#include <cmath>

#include "support/numeric.h"

namespace clic::loop {
namespace {

using spline::Pose;

/// n poses on a circle of radius r (m), heading along it, with a gentle height wave and roll.
std::vector<Pose> CircleTruth(int n, double r) {
  std::vector<Pose> poses(static_cast<size_t>(n));
  for (int k = 0; k < n; ++k) {
    const double a = 2.0 * M_PI * k / n;
    Pose& pose = poses[static_cast<size_t>(k)];
    pose.p_w_b = Eigen::Vector3d(r * std::cos(a), r * std::sin(a), 0.5 * std::sin(2.0 * a));
    pose.q_w_b = so3::Exp(Eigen::Vector3d(0.0, 0.0, a + M_PI / 2)) * so3::Exp(Eigen::Vector3d(0.05 * std::sin(3.0 * a), 0.0, 0.0));
  }
  return poses;
}

/// Odometry edges from the truth with a constant yaw error (rad) and scale error per edge.
std::vector<PoseGraphEdge> DriftingOdometry(const std::vector<Pose>& truth, double yaw_error, double scale_error,
                                            const Matrix6d& sqrt_info) {
  std::vector<PoseGraphEdge> edges;
  for (size_t k = 0; k + 1 < truth.size(); ++k) {
    PoseGraphEdge e = MakeEdge(static_cast<int>(k), static_cast<int>(k + 1), truth[k], truth[k + 1], sqrt_info);
    e.dq = e.dq * so3::Exp(Eigen::Vector3d(0.0, 0.0, yaw_error));
    e.dp *= 1.0 + scale_error;
    edges.push_back(e);
  }
  return edges;
}

/// Dead reckoning from the truth's first pose along the odometry edges.
std::vector<Pose> Integrate(const Pose& start, const std::vector<PoseGraphEdge>& odometry) {
  std::vector<Pose> poses{start};
  for (const PoseGraphEdge& e : odometry) {
    const Pose& a = poses.back();
    poses.push_back({(a.q_w_b * e.dq).normalized(), a.p_w_b + a.q_w_b * e.dp});
  }
  return poses;
}

double PositionRmse(const std::vector<Pose>& a, const std::vector<Pose>& b) {
  double sum = 0.0;
  for (size_t k = 0; k < a.size(); ++k) sum += (a[k].p_w_b - b[k].p_w_b).squaredNorm();
  return std::sqrt(sum / static_cast<double>(a.size()));
}

double RotationRmse(const std::vector<Pose>& a, const std::vector<Pose>& b) {
  double sum = 0.0;
  for (size_t k = 0; k < a.size(); ++k) sum += so3::Minus(a[k].q_w_b, b[k].q_w_b).squaredNorm();
  return std::sqrt(sum / static_cast<double>(a.size()));
}

struct DriftCase {
  std::vector<Pose> truth, poses;
  std::vector<PoseGraphEdge> edges;
};

/// A circle of n poses whose odometry edges drift by yaw_drift (rad) in total, spread evenly, and
/// by a scale error per edge; dead reckoning from the true first pose; one loop edge from the
/// truth, last -> first. Sigmas 0.01 rad and 0.05 m on every edge.
DriftCase MakeDriftCase(int n, double radius, double yaw_drift, double scale_error) {
  DriftCase c;
  c.truth = CircleTruth(n, radius);
  const Matrix6d L = SqrtInfoFromSigmas(0.01, 0.05);
  c.edges = DriftingOdometry(c.truth, yaw_drift / (n - 1), scale_error, L);
  c.poses = Integrate(c.truth.front(), c.edges);
  PoseGraphEdge loop_edge = MakeEdge(n - 1, 0, c.truth.back(), c.truth.front(), L);
  loop_edge.is_loop = true;
  c.edges.push_back(loop_edge);
  return c;
}

/// Errors against the truth: end point (m), position RMSE (m), rotation RMSE (rad).
struct GraphErrors {
  double end_m, rmse_m, rmse_rad;
};

GraphErrors Errors(const DriftCase& c) {
  return {(c.poses.back().p_w_b - c.truth.back().p_w_b).norm(), PositionRmse(c.poses, c.truth), RotationRmse(c.poses, c.truth)};
}

constexpr double kYawDrift = 30.0 * M_PI / 180.0;

TEST(PoseGraph, LoopEdgeRemovesTheDriftOfACircle) {
  // 100 poses on a circle of 20 m (1.26 m apart), 0.3 deg of yaw and 1 % of scale error per edge.
  DriftCase c = MakeDriftCase(100, 20.0, kYawDrift, 0.01);
  const GraphErrors before = Errors(c);
  PoseGraphSummary summary;
  ASSERT_TRUE(OptimizePoseGraph(&c.poses, c.edges, {0}, &summary)) << summary.message;
  const GraphErrors after = Errors(c);
  // Measured: end point 9.73 m -> 0.0065 m; position RMSE 6.39 m -> 0.273 m (23x); rotation RMSE
  // 0.303 rad -> 0.0034 rad (89x); 7 iterations. What stays is the scale error: a uniformly scaled
  // loop closes as well, and 1 % of the 20 m radius is 0.2 m.
  EXPECT_GT(before.end_m, 9.0);
  EXPECT_GT(before.rmse_m, 6.0);
  EXPECT_LT(after.end_m, 0.01);
  EXPECT_LT(after.rmse_m, 0.35);
  EXPECT_LT(after.rmse_m, before.rmse_m / 15.0);
  EXPECT_LT(after.rmse_rad, 0.005);
  EXPECT_LT(after.rmse_rad, before.rmse_rad / 50.0);
  EXPECT_TRUE(summary.converged) << summary.message;
  EXPECT_LT(summary.final_cost, 1e-3 * summary.initial_cost);
  EXPECT_GT(summary.iterations, 0);
  EXPECT_GT(summary.solve_time_s, 0.0);
  // The held pose does not move.
  EXPECT_LT((c.poses[0].p_w_b - c.truth[0].p_w_b).norm(), 1e-12);
  EXPECT_LT(so3::Minus(c.poses[0].q_w_b, c.truth[0].q_w_b).norm(), 1e-12);

  // The yaw drift alone: measured position RMSE 6.48 m -> 0.081 m (80x).
  DriftCase yaw_only = MakeDriftCase(100, 20.0, kYawDrift, 0.0);
  const double rmse_before = Errors(yaw_only).rmse_m;
  ASSERT_TRUE(OptimizePoseGraph(&yaw_only.poses, yaw_only.edges, {0}, &summary)) << summary.message;
  EXPECT_LT(Errors(yaw_only).rmse_m, 0.12);
  EXPECT_LT(Errors(yaw_only).rmse_m, rmse_before / 50.0);
}

TEST(PoseGraph, HuberLossOnTheLoopEdgeStillClosesIt) {
  // Huber keeps pulling with a bounded force while the loop residual is large, then turns quadratic.
  DriftCase c = MakeDriftCase(100, 20.0, kYawDrift, 0.01);
  PoseGraphOptions options;
  options.loop_loss = {"huber", 1.0};
  PoseGraphSummary summary;
  ASSERT_TRUE(OptimizePoseGraph(&c.poses, c.edges, {0}, &summary, options)) << summary.message;
  // Measured: as without the loss, end point 0.0065 m, position RMSE 0.273 m (9 iterations).
  EXPECT_LT(Errors(c).end_m, 0.01);
  EXPECT_LT(Errors(c).rmse_m, 0.35);
}

TEST(PoseGraph, ChainOfThreeThousandPoses) {
  // The size of a long session's keyscans: 3000 poses on a circle of 600 m, 30 deg of yaw drift.
  DriftCase c = MakeDriftCase(3000, 600.0, kYawDrift, 0.0);
  const GraphErrors before = Errors(c);
  PoseGraphSummary summary;
  ASSERT_TRUE(OptimizePoseGraph(&c.poses, c.edges, {0}, &summary)) << summary.message;
  const GraphErrors after = Errors(c);
  // Measured: end point 287 m -> 2e-4 m, position RMSE 195 m -> 0.72 m (270x), 51 iterations,
  // 0.6-1.1 s of solve on a shared core.
  EXPECT_LT(after.end_m, 0.01);
  EXPECT_LT(after.rmse_m, 1.0);
  EXPECT_LT(after.rmse_m, before.rmse_m / 150.0);
  EXPECT_TRUE(summary.converged) << summary.message;
}

TEST(PoseGraph, EmptyFixedHoldsTheFirstPose) {
  DriftCase c = MakeDriftCase(30, 5.0, kYawDrift, 0.01);
  const Pose first = c.poses.front();
  ASSERT_TRUE(OptimizePoseGraph(&c.poses, c.edges, {}, nullptr));
  EXPECT_LT((c.poses[0].p_w_b - first.p_w_b).norm(), 1e-12);
}

TEST(PoseGraph, RejectsInvalidInputAndLeavesThePoses) {
  DriftCase c = MakeDriftCase(10, 5.0, kYawDrift, 0.01);
  const std::vector<Pose> before = c.poses;
  PoseGraphSummary summary;
  std::vector<Pose> empty;
  EXPECT_FALSE(OptimizePoseGraph(&empty, {}, {}, &summary));
  std::vector<PoseGraphEdge> bad = c.edges;
  bad.back().j = 10;
  EXPECT_FALSE(OptimizePoseGraph(&c.poses, bad, {0}, &summary));
  EXPECT_NE(summary.message.find("out of range"), std::string::npos) << summary.message;
  bad.back().j = bad.back().i;
  EXPECT_FALSE(OptimizePoseGraph(&c.poses, bad, {0}, &summary));
  EXPECT_FALSE(OptimizePoseGraph(&c.poses, c.edges, {-1}, &summary));
  PoseGraphOptions options;
  options.loop_loss.type = "tukey";
  EXPECT_FALSE(OptimizePoseGraph(&c.poses, c.edges, {0}, &summary, options));
  EXPECT_NE(summary.message.find("unknown loss"), std::string::npos) << summary.message;
  for (size_t k = 0; k < before.size(); ++k) EXPECT_EQ(c.poses[k].p_w_b, before[k].p_w_b);
  // No edges: nothing to optimize, which is no failure.
  EXPECT_TRUE(OptimizePoseGraph(&c.poses, {}, {0}, &summary)) << summary.message;
  for (size_t k = 0; k < before.size(); ++k) EXPECT_EQ(c.poses[k].p_w_b, before[k].p_w_b);
}

TEST(OdometryEdges, ExactOnTheirPosesWithDistanceScaledSigmas) {
  const std::vector<Pose> truth = CircleTruth(20, 10.0);
  OdometryEdgeOptions o;
  o.rotation_sigma = 0.01;
  o.translation_sigma = 0.1;
  const std::vector<PoseGraphEdge> edges = OdometryEdges(truth, o);
  ASSERT_EQ(edges.size(), truth.size() - 1);
  for (const PoseGraphEdge& e : edges) {
    ASSERT_EQ(e.j, e.i + 1);
    const factor::PoseGraphEdgeFactor f(e.dq, e.dp, e.sqrt_info);
    Pose a = truth[static_cast<size_t>(e.i)], b = truth[static_cast<size_t>(e.j)];
    const double* params[4] = {a.q_w_b.coeffs().data(), a.p_w_b.data(), b.q_w_b.coeffs().data(), b.p_w_b.data()};
    Eigen::Matrix<double, 6, 1> r;
    ASSERT_TRUE(f.Evaluate(params, r.data(), nullptr));
    EXPECT_LT(r.norm(), 1e-9);
    EXPECT_DOUBLE_EQ(e.sqrt_info(0, 0), 100.0);
    EXPECT_DOUBLE_EQ(e.sqrt_info(5, 5), 10.0);
    EXPECT_FALSE(e.is_loop);
  }
  // Scaled: sigma * sqrt(d), d = the chord 2 r sin(pi / 20) of the circle (height wave aside).
  o.scale_with_distance = true;
  const std::vector<PoseGraphEdge> scaled = OdometryEdges(truth, o);
  const double d = (truth[1].p_w_b - truth[0].p_w_b).norm();
  EXPECT_NEAR(scaled[0].sqrt_info(0, 0), 1.0 / (0.01 * std::sqrt(d)), 1e-9);
  EXPECT_NEAR(scaled[0].sqrt_info(3, 3), 1.0 / (0.1 * std::sqrt(d)), 1e-9);
  // A standing robot: the floor of the distance.
  const std::vector<PoseGraphEdge> still = OdometryEdges({truth[0], truth[0]}, o);
  EXPECT_NEAR(still[0].sqrt_info(3, 3), 1.0 / (0.1 * std::sqrt(o.min_distance_m)), 1e-9);
}

}  // namespace
}  // namespace clic::loop
