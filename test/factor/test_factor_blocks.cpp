// Each factor's Blocks(): the parameter blocks in the order of its template, one block per
// parameter of the size the factor declares.
#include <gtest/gtest.h>

#include <map>
#include <memory>

#include "clic/factor/imu_factor.h"
#include "clic/factor/lidar_factor.h"
#include "clic/factor/pose_factors.h"
#include "clic/factor/visual_factor.h"
#include "clic/spline/trajectory.h"

namespace clic::factor {
namespace {

constexpr int64_t kDtNs = 30000000;

/// A spline of 10 knots and the other blocks a factor can take, each with its size, and the
/// check that a block list names them as a factor declares them.
struct Blocks {
  spline::CubicTrajectory traj{kDtNs, 0};
  Eigen::Vector3d b_g{0.01, -0.02, 0.03}, b_a{0.1, 0.2, -0.1}, b_g2 = b_g, b_a2 = b_a;
  double t_i = 0.004, t_c = -0.002, rho = 0.2;
  Eigen::Vector2d tilt{0.01, -0.02};
  Eigen::Quaterniond q_x = Eigen::Quaterniond::Identity();  ///< an extrinsic's rotation
  Eigen::Vector3d t_x{0.1, 0.0, -0.2};
  std::map<const double*, int> size;  ///< every block's size

  Blocks() {
    for (int k = 0; k < 10; ++k) traj.PushKnot(Eigen::Quaterniond::Identity(), Eigen::Vector3d(k, 0.0, 0.0));
    for (int64_t k = 0; k < 10; ++k) {
      size[traj.RotationKnot(k).coeffs().data()] = 4;
      size[traj.PositionKnot(k).data()] = 3;
    }
    for (const double* b : {b_g.data(), b_a.data(), b_g2.data(), b_a2.data(), t_x.data()}) size[b] = 3;
    for (const double* b : {&t_i, &t_c, &rho}) size[b] = 1;
    size[tilt.data()] = 2;
    size[q_x.coeffs().data()] = 4;
  }
  double* Rot(int64_t k) { return traj.RotationKnot(k).coeffs().data(); }
  double* Pos(int64_t k) { return traj.PositionKnot(k).data(); }

  /// The factor's declared block sizes are those of `blocks`, every block known and distinct.
  void ExpectFits(const ceres::CostFunction& f, const std::vector<double*>& blocks) const {
    const std::vector<int32_t>& sizes = f.parameter_block_sizes();
    ASSERT_EQ(sizes.size(), blocks.size());
    for (size_t i = 0; i < blocks.size(); ++i) {
      ASSERT_EQ(size.count(blocks[i]), 1u) << "block " << i;
      EXPECT_EQ(size.at(blocks[i]), sizes[i]) << "block " << i;
      for (size_t j = 0; j < i; ++j) EXPECT_NE(blocks[i], blocks[j]) << "blocks " << j << " and " << i;
    }
  }
};

std::vector<double*> Knots(Blocks& b, int64_t segment, bool rotations, bool positions) {
  std::vector<double*> out;
  for (int m = 0; rotations && m < kOrder; ++m) out.push_back(b.Rot(segment + m));
  for (int m = 0; positions && m < kOrder; ++m) out.push_back(b.Pos(segment + m));
  return out;
}

TEST(FactorBlocks, ImuFactorTakesTheSegmentsKnotsThenBiasesOffsetAndTilt) {
  Blocks b;
  const ImuFactor f({3, 0.4 * kDtNs}, kDtNs, Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, 9.81),
                    Eigen::Vector3d(0, 0, -9.81), ImuNoise{});
  const auto blocks = ImuFactor::Blocks(b.traj, 3, b.b_g.data(), b.b_a.data(), &b.t_i, b.tilt.data());
  b.ExpectFits(f, blocks);
  auto expected = Knots(b, 3, true, true);
  expected.insert(expected.end(), {b.b_g.data(), b.b_a.data(), &b.t_i, b.tilt.data()});
  EXPECT_EQ(blocks, expected);
  EXPECT_EQ(blocks[ImuFactor::kTimeOffsetBlock], &b.t_i);
  EXPECT_EQ(blocks[ImuFactor::kGyroBiasBlock], b.b_g.data());
  EXPECT_EQ(blocks[ImuFactor::kAccelBiasBlock], b.b_a.data());
  EXPECT_EQ(blocks[ImuFactor::kTiltBlock], b.tilt.data());
  EXPECT_EQ(static_cast<int>(blocks.size()), ImuFactor::kNumBlocks);
}

TEST(FactorBlocks, BiasWalkLidarAndPoseFactorsTakeTheirDocumentedBlocks) {
  Blocks b;
  const BiasRandomWalkFactor walk(1e-4, 1e-3, 0.12);
  const auto walk_blocks = BiasRandomWalkFactor::Blocks(b.b_g.data(), b.b_a.data(), b.b_g2.data(), b.b_a2.data());
  b.ExpectFits(walk, walk_blocks);
  EXPECT_EQ(walk_blocks, (std::vector<double*>{b.b_g.data(), b.b_a.data(), b.b_g2.data(), b.b_a2.data()}));

  const LidarPlaneFactor plane(Eigen::Vector3d(1, 2, 3), Eigen::Vector3d::UnitZ(), -1.0, 0.5, 1e9 / kDtNs, 0.05);
  const auto plane_blocks = LidarPlaneFactor::Blocks(b.traj, 2, b.q_x.coeffs().data(), b.t_x.data());
  b.ExpectFits(plane, plane_blocks);
  auto expected = Knots(b, 2, true, true);
  expected.insert(expected.end(), {b.q_x.coeffs().data(), b.t_x.data()});
  EXPECT_EQ(plane_blocks, expected);
  const LidarSegmentFactor segment({{Eigen::Vector3d(1, 2, 3), Eigen::Vector3d::UnitZ(), -1.0, 0.5}}, 1e9 / kDtNs, 0.05,
                                   LossOptions{});
  b.ExpectFits(segment, LidarSegmentFactor::Blocks(b.traj, 2, b.q_x.coeffs().data(), b.t_x.data()));

  const double inv_dt = 1e9 / kDtNs;
  const VelocityFactor velocity(Eigen::Vector3d::Zero(), 0.5, inv_dt, 0.1);
  b.ExpectFits(velocity, VelocityFactor::Blocks(b.traj, 4));
  EXPECT_EQ(VelocityFactor::Blocks(b.traj, 4), Knots(b, 4, false, true));
  const AngularVelocityFactor rate(Eigen::Vector3d::Zero(), 0.5, inv_dt, 0.1);
  b.ExpectFits(rate, AngularVelocityFactor::Blocks(b.traj, 4));
  EXPECT_EQ(AngularVelocityFactor::Blocks(b.traj, 4), Knots(b, 4, true, false));
  const AbsolutePoseFactor pose(Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero(), 0.0, inv_dt, Matrix6d::Identity());
  b.ExpectFits(pose, AbsolutePoseFactor::Blocks(b.traj, 1));
  EXPECT_EQ(AbsolutePoseFactor::Blocks(b.traj, 1), Knots(b, 1, true, true));
  const BodyVelocityFactor body(Eigen::Vector3d::Zero(), 0.5, inv_dt, 0.1);
  b.ExpectFits(body, BodyVelocityFactor::Blocks(b.traj, 5));
  EXPECT_EQ(BodyVelocityFactor::Blocks(b.traj, 5), Knots(b, 5, true, true));
  // Two times whose segments share knots 3 and 4: each knot once.
  const RelativePoseFactor relative(1, 0.5, 3, 0.2, inv_dt, Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero(),
                                    Matrix6d::Identity());
  const auto relative_blocks = relative.Blocks(b.traj);
  b.ExpectFits(relative, relative_blocks);
  std::vector<double*> union_blocks;
  for (int64_t k = 1; k <= 6; ++k) union_blocks.push_back(b.Rot(k));
  for (int64_t k = 1; k <= 6; ++k) union_blocks.push_back(b.Pos(k));
  EXPECT_EQ(relative_blocks, union_blocks);
}

TEST(FactorBlocks, ReprojectionFactorsTakeTheUnionOfTheirFramesKnotsThenCameraBlocks) {
  Blocks b;
  std::string error;
  const std::shared_ptr<const visual::CameraModel> camera =
      visual::MakeCameraModel({"pinhole", 640, 480, {400.0, 400.0, 320.0, 240.0}}, &error);
  ASSERT_TRUE(camera) << error;
  const Eigen::Vector3d bearing = Eigen::Vector3d(0.1, 0.0, 1.0).normalized();
  const Eigen::Vector2d uv(330.0, 240.0);
  // Anchor in segment 2, target in segment 4: knots 2..7.
  const ReprojectionFactor full({2, 0.3 * kDtNs}, {4, 0.6 * kDtNs}, kDtNs, bearing, uv, camera, 1.0);
  const auto full_blocks = full.Blocks(b.traj, b.q_x.coeffs().data(), b.t_x.data(), &b.rho, &b.t_c);
  b.ExpectFits(full, full_blocks);
  std::vector<double*> expected;
  for (int64_t k = 2; k <= 7; ++k) expected.push_back(b.Rot(k));
  for (int64_t k = 2; k <= 7; ++k) expected.push_back(b.Pos(k));
  expected.insert(expected.end(), {b.q_x.coeffs().data(), b.t_x.data(), &b.rho, &b.t_c});
  EXPECT_EQ(full_blocks, expected);

  const HeldAnchorReprojectionFactor held_anchor(Eigen::Isometry3d::Identity(), {5, 0.1 * kDtNs}, kDtNs,
                                                 Eigen::Isometry3d::Identity(), bearing, uv, camera, 1.0);
  const auto anchor_blocks = held_anchor.Blocks(b.traj, &b.rho, &b.t_c);
  b.ExpectFits(held_anchor, anchor_blocks);
  expected = Knots(b, 5, true, true);
  expected.insert(expected.end(), {&b.rho, &b.t_c});
  EXPECT_EQ(anchor_blocks, expected);

  const HeldFramesReprojectionFactor held_frames(Eigen::Isometry3d::Identity(), bearing, uv, camera, 1.0);
  b.ExpectFits(held_frames, HeldFramesReprojectionFactor::Blocks(&b.rho));
  const InverseDistancePriorFactor depth(0.2, 0.01);
  b.ExpectFits(depth, InverseDistancePriorFactor::Blocks(&b.rho));
}

TEST(FactorBlocks, PoseGraphEdgeTakesBothPosesRotationThenPosition) {
  Blocks b;
  const PoseGraphEdgeFactor edge(Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero(), Matrix6d::Identity());
  const auto blocks = PoseGraphEdgeFactor::Blocks(b.Rot(0), b.Pos(0), b.Rot(1), b.Pos(1));
  b.ExpectFits(edge, blocks);
}

}  // namespace
}  // namespace clic::factor
