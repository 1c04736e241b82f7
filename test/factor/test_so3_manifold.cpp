#include "clic/factor/so3_manifold.h"

#include <ceres/manifold_test_utils.h>
#include <gtest/gtest.h>

#include "support/numeric.h"

namespace clic {
namespace {

using ceres::HasCorrectMinusJacobianAt;
using ceres::HasCorrectPlusJacobianAt;
using ceres::HasCorrectRightMultiplyByPlusJacobianAt;
using ceres::MinusPlusIsIdentityAt;
using ceres::MinusPlusJacobianIsIdentityAt;
using ceres::PlusMinusIsIdentityAt;
using ceres::XMinusXIsZeroAt;
using ceres::XPlusZeroIsXAt;

Eigen::VectorXd Coeffs(const Eigen::Quaterniond& q) { return Eigen::Vector4d(q.coeffs()); }

// Ceres' own invariant checks, one by one. (EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD also demands
// Plus(x, Minus(y, x)) == y coefficient-wise, which a shortest-rotation Minus meets only for y in
// the hemisphere of x; y is chosen there, as a rotation y and -y are the same.)
TEST(So3Manifold, SatisfiesCeresManifoldInvariants) {
  std::mt19937 rng(11);
  const So3Manifold manifold;
  constexpr double kTolerance = 1e-9;
  for (int trial = 0; trial < 40; ++trial) {
    const Eigen::Quaterniond qx = test::RandomRotation(rng);
    // Tangent steps up to ~3 rad (beyond pi, Minus(Plus(x, d), x) correctly returns the short way).
    const Eigen::Vector3d d = test::RandomRotationVector(rng, 0.075 * (trial + 1));
    Eigen::Quaterniond qy = test::RandomRotation(rng);
    if ((qx.conjugate() * qy).w() < 0.0) qy.coeffs() *= -1.0;
    const Eigen::VectorXd x = Coeffs(qx), y = Coeffs(qy);
    const Eigen::VectorXd delta = d;
    EXPECT_THAT(manifold, XPlusZeroIsXAt(x, kTolerance));
    EXPECT_THAT(manifold, XMinusXIsZeroAt(x, kTolerance));
    EXPECT_THAT(manifold, MinusPlusIsIdentityAt(x, delta, kTolerance));
    EXPECT_THAT(manifold, PlusMinusIsIdentityAt(x, x, kTolerance));
    EXPECT_THAT(manifold, PlusMinusIsIdentityAt(x, y, kTolerance));
    EXPECT_THAT(manifold, HasCorrectPlusJacobianAt(x, kTolerance));
    EXPECT_THAT(manifold, HasCorrectMinusJacobianAt(x, kTolerance));
    EXPECT_THAT(manifold, MinusPlusJacobianIsIdentityAt(x, kTolerance));
    EXPECT_THAT(manifold, HasCorrectRightMultiplyByPlusJacobianAt(x, kTolerance));
  }
}

TEST(So3Manifold, PlusIsRightPerturbation) {
  std::mt19937 rng(12);
  const So3Manifold manifold;
  const Eigen::Quaterniond q = test::RandomRotation(rng);
  const Eigen::Vector3d d(0.1, -0.2, 0.3);
  Eigen::Quaterniond out;
  ASSERT_TRUE(manifold.Plus(q.coeffs().data(), d.data(), out.coeffs().data()));
  const Eigen::Matrix3d expected = q.toRotationMatrix() * so3::Exp(d).toRotationMatrix();
  EXPECT_LT((out.toRotationMatrix() - expected).norm(), 1e-14);
  // And not the left one.
  const Eigen::Matrix3d left = so3::Exp(d).toRotationMatrix() * q.toRotationMatrix();
  EXPECT_GT((out.toRotationMatrix() - left).norm(), 1e-3);
}

}  // namespace
}  // namespace clic
