#include "clic/lie/so3.h"

#include <gtest/gtest.h>

#include <cmath>

#include "support/numeric.h"

namespace clic {
namespace {

using test::NumericJacobian3;
using test::RandomRotation;
using test::RandomRotationVector;
using test::RandomVector;
using test::RelativeError;

constexpr double kPi = M_PI;

TEST(So3, HatVeeRoundTripAndCrossProduct) {
  std::mt19937 rng(1);
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector3d v = RandomVector(rng), w = RandomVector(rng);
    EXPECT_LT((so3::Vee(so3::Hat(v)) - v).norm(), 1e-15);
    EXPECT_LT((so3::Hat(v) * w - v.cross(w)).norm(), 1e-14);
    EXPECT_LT((so3::Hat(v) + so3::Hat(v).transpose()).norm(), 1e-15);
  }
}

TEST(So3, ExpMatchesAngleAxis) {
  std::mt19937 rng(2);
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector3d phi = RandomVector(rng, 1.5);
    const Eigen::Matrix3d expected = Eigen::AngleAxisd(phi.norm(), phi.normalized()).toRotationMatrix();
    EXPECT_LT((so3::Exp(phi).toRotationMatrix() - expected).norm(), 1e-14);
    EXPECT_NEAR(so3::Exp(phi).norm(), 1.0, 1e-15);
  }
}

TEST(So3, LogInvertsExpOverTheWholeBall) {
  std::mt19937 rng(3);
  // Random angles in (0, pi), and the hard cases: tiny, around the series threshold, near pi.
  std::vector<double> angles = {0.0,  1e-12, 1e-9, 1e-6,         0.99e-5,      1.01e-5,
                                1e-4, 0.5,   3.0,  kPi - 1e-4, kPi - 1e-7, kPi - 1e-10};
  std::uniform_real_distribution<double> u(0.0, kPi);
  for (int i = 0; i < 50; ++i) angles.push_back(u(rng));
  for (double angle : angles) {
    const Eigen::Vector3d phi = RandomRotationVector(rng, angle);
    const Eigen::Vector3d back = so3::Log(so3::Exp(phi));
    EXPECT_LT((back - phi).norm(), 1e-9 * std::max(1.0, angle)) << "angle " << angle;
    // Near zero the relative accuracy matters too.
    if (angle > 0.0 && angle < 1e-4) {
      EXPECT_LT((back - phi).norm() / angle, 1e-9) << angle;
    }
  }
}

TEST(So3, LogIsSignInvariantAndShortest) {
  std::mt19937 rng(4);
  for (int i = 0; i < 50; ++i) {
    const Eigen::Quaterniond q = RandomRotation(rng);
    const Eigen::Quaterniond neg(-q.w(), -q.x(), -q.y(), -q.z());
    const Eigen::Vector3d a = so3::Log(q), b = so3::Log(neg);
    EXPECT_LT((a - b).norm(), 1e-14);
    EXPECT_LE(a.norm(), kPi + 1e-12);
    EXPECT_LT((so3::Exp(a).toRotationMatrix() - q.toRotationMatrix()).norm(), 1e-13);
  }
}

TEST(So3, LogAtExactlyPiGivesAngleThatReproducesTheRotation) {
  // w == 0: the rotation by pi about an axis; Log must return |phi| = pi along +-axis.
  const Eigen::Vector3d axis = Eigen::Vector3d(1.0, -2.0, 0.5).normalized();
  const Eigen::Quaterniond q(0.0, axis.x(), axis.y(), axis.z());
  const Eigen::Vector3d phi = so3::Log(q);
  EXPECT_NEAR(phi.norm(), kPi, 1e-14);
  EXPECT_NEAR(std::abs(phi.normalized().dot(axis)), 1.0, 1e-14);
  EXPECT_LT((so3::Exp(phi).toRotationMatrix() - q.toRotationMatrix()).norm(), 1e-14);
  // Tiny w of either sign near pi stays finite and accurate.
  for (double w : {1e-13, -1e-13}) {
    Eigen::Quaterniond qq(w, axis.x(), axis.y(), axis.z());
    qq.normalize();
    EXPECT_LT((so3::Exp(so3::Log(qq)).toRotationMatrix() - qq.toRotationMatrix()).norm(), 1e-12);
  }
}

/// Angles for the Jacobian tests: zero, tiny, around the series threshold, generic, near pi.
std::vector<double> JacobianAngles() { return {0.0, 1e-8, 0.99e-5, 1.01e-5, 0.3, 1.7, 2.9, kPi - 1e-3}; }

TEST(So3, RightJacobianMatchesNumericDifferentiation) {
  std::mt19937 rng(5);
  for (double angle : JacobianAngles()) {
    const Eigen::Vector3d phi = RandomRotationVector(rng, angle);
    // Exp(phi + d) = Exp(phi) Exp(Jr(phi) d)  =>  Jr = d/dd Log(Exp(phi)^-1 Exp(phi + d)).
    const Eigen::Matrix3d num = NumericJacobian3<3>([&](const Eigen::Vector3d& d) -> Eigen::Vector3d {
      return so3::Minus(so3::Exp((phi + d).eval()), so3::Exp(phi));
    });
    EXPECT_LT(RelativeError(so3::RightJacobian(phi), num), 1e-8) << "angle " << angle;
  }
}

TEST(So3, LeftJacobianMatchesNumericDifferentiation) {
  std::mt19937 rng(6);
  for (double angle : JacobianAngles()) {
    const Eigen::Vector3d phi = RandomRotationVector(rng, angle);
    // Exp(phi + d) = Exp(Jl(phi) d) Exp(phi)  =>  Jl = d/dd Log(Exp(phi + d) Exp(phi)^-1).
    const Eigen::Matrix3d num = NumericJacobian3<3>([&](const Eigen::Vector3d& d) -> Eigen::Vector3d {
      return so3::Log(Eigen::Quaterniond(so3::Exp((phi + d).eval()) * so3::Exp(phi).conjugate()));
    });
    EXPECT_LT(RelativeError(so3::LeftJacobian(phi), num), 1e-8) << "angle " << angle;
    EXPECT_LT((so3::LeftJacobian(phi) - so3::Exp(phi).toRotationMatrix() * so3::RightJacobian(phi)).norm(),
              1e-12);
  }
}

TEST(So3, InverseJacobiansMatchNumericDifferentiationOfLog) {
  std::mt19937 rng(7);
  for (double angle : JacobianAngles()) {
    const Eigen::Vector3d phi = RandomRotationVector(rng, angle);
    const Eigen::Quaterniond r = so3::Exp(phi);
    // Log(Exp(phi) Exp(d)) = phi + Jr^-1 d;  Log(Exp(d) Exp(phi)) = phi + Jl^-1 d.
    const Eigen::Matrix3d num_r = NumericJacobian3<3>([&](const Eigen::Vector3d& d) -> Eigen::Vector3d {
      return so3::Log(Eigen::Quaterniond(r * so3::Exp(d)));
    });
    const Eigen::Matrix3d num_l = NumericJacobian3<3>([&](const Eigen::Vector3d& d) -> Eigen::Vector3d {
      return so3::Log(Eigen::Quaterniond(so3::Exp(d) * r));
    });
    EXPECT_LT(RelativeError(so3::RightJacobianInverse(phi), num_r), 1e-7) << "angle " << angle;
    EXPECT_LT(RelativeError(so3::LeftJacobianInverse(phi), num_l), 1e-7) << "angle " << angle;
    EXPECT_LT((so3::RightJacobian(phi) * so3::RightJacobianInverse(phi) - Eigen::Matrix3d::Identity()).norm(),
              1e-12);
    EXPECT_LT((so3::LeftJacobian(phi) * so3::LeftJacobianInverse(phi) - Eigen::Matrix3d::Identity()).norm(),
              1e-12);
  }
}

TEST(So3, InverseRightJacobianIsFiniteAtPi) {
  const Eigen::Vector3d phi = Eigen::Vector3d(0.0, 0.0, kPi);
  const Eigen::Matrix3d jr_inv = so3::RightJacobianInverse(phi);
  EXPECT_TRUE(jr_inv.allFinite());
  EXPECT_LT((so3::RightJacobian(phi) * jr_inv - Eigen::Matrix3d::Identity()).norm(), 1e-12);
}

TEST(So3, PlusMinusAreInverse) {
  std::mt19937 rng(8);
  for (int i = 0; i < 30; ++i) {
    const Eigen::Quaterniond q = RandomRotation(rng);
    const Eigen::Vector3d d = RandomRotationVector(rng, 0.1 + 0.1 * i);  // up to 3.0 rad
    EXPECT_LT((so3::Minus(so3::Plus(q, d), q) - d).norm(), 1e-12);
  }
}

}  // namespace
}  // namespace clic
