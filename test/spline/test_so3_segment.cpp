#include "clic/spline/so3_segment.h"

#include <gtest/gtest.h>

#include <array>
#include <string>

#include "support/numeric.h"

namespace clic::spline {
namespace {

constexpr int kN = 4;
constexpr double kDt = 0.03;
constexpr double kPi = M_PI;

/// N rotation knots with a pointer array in the Ceres layout.
struct Knots {
  std::array<Eigen::Quaterniond, kN> q;
  std::array<const double*, kN> Pointers() const {
    std::array<const double*, kN> p;
    for (int m = 0; m < kN; ++m) p[m] = q[m].coeffs().data();
    return p;
  }
  So3Segment<kN> Segment(double u) const { return So3Segment<kN>(Pointers().data(), u, 1.0 / kDt); }
  /// The same segment with knot m perturbed on the right by delta.
  So3Segment<kN> Perturbed(double u, int m, const Eigen::Vector3d& delta) const {
    Knots k = *this;
    k.q[m] = so3::Plus(q[m], delta);
    return k.Segment(u);
  }
};

/// Consecutive knots differ by rotations of the given angles (random axes).
Knots MakeKnots(std::mt19937& rng, const std::array<double, kN - 1>& angles) {
  Knots k;
  k.q[0] = test::RandomRotation(rng);
  for (int j = 1; j < kN; ++j) k.q[j] = so3::Plus(k.q[j - 1], test::RandomRotationVector(rng, angles[j - 1]));
  return k;
}

struct Case {
  std::string name;
  Knots knots;
};

/// Random states plus the hard cases: zero rotation, tiny rotations, rotations near pi.
std::vector<Case> Cases() {
  std::mt19937 rng(31);
  std::vector<Case> cases;
  std::uniform_real_distribution<double> angle(0.0, 2.0);
  for (int i = 0; i < 6; ++i) cases.push_back({"random" + std::to_string(i), MakeKnots(rng, {angle(rng), angle(rng), angle(rng)})});
  cases.push_back({"zero rotation", MakeKnots(rng, {0.0, 0.0, 0.0})});
  Knots identity;
  identity.q.fill(Eigen::Quaterniond::Identity());
  cases.push_back({"identity knots", identity});
  cases.push_back({"tiny rotations", MakeKnots(rng, {1e-7, 3e-6, 2e-5})});
  cases.push_back({"near pi", MakeKnots(rng, {kPi - 1e-3, kPi - 1e-3, kPi - 1e-3})});
  cases.push_back({"mixed", MakeKnots(rng, {kPi - 1e-2, 0.0, 1.0})});
  return cases;
}

/// u = 0, u ~ 0, interior, u ~ 1-, u = 1.
const std::vector<double> kUs = {0.0, 1e-9, 0.31, 0.5, 0.77, 1.0 - 1e-9, 1.0};

double Tolerance(const Eigen::MatrixXd& ana) { return 1e-6 * std::max(1.0, ana.cwiseAbs().maxCoeff()); }

TEST(So3Segment, RotationJacobianMatchesNumeric) {
  for (const Case& c : Cases()) {
    for (double u : kUs) {
      So3Jacobian<kN> J;
      const Eigen::Quaterniond r = c.knots.Segment(u).Rotation(&J);
      for (int m = 0; m < kN; ++m) {
        const Eigen::Matrix3d num = test::NumericJacobian3<3>([&](const Eigen::Vector3d& d) -> Eigen::Vector3d {
          return so3::Minus(c.knots.Perturbed(u, m, d).Rotation(), r);
        });
        EXPECT_LT((J.d_knot[m] - num).cwiseAbs().maxCoeff(), Tolerance(J.d_knot[m]))
            << c.name << " u=" << u << " knot " << m << "\nanalytic\n" << J.d_knot[m] << "\nnumeric\n" << num;
      }
    }
  }
}

TEST(So3Segment, AngularVelocityJacobianMatchesNumeric) {
  for (const Case& c : Cases()) {
    for (double u : kUs) {
      So3Jacobian<kN> J;
      c.knots.Segment(u).AngularVelocity(&J);
      for (int m = 0; m < kN; ++m) {
        const Eigen::Matrix3d num = test::NumericJacobian3<3>([&](const Eigen::Vector3d& d) -> Eigen::Vector3d {
          return c.knots.Perturbed(u, m, d).AngularVelocity();
        });
        EXPECT_LT((J.d_knot[m] - num).cwiseAbs().maxCoeff(), Tolerance(J.d_knot[m]))
            << c.name << " u=" << u << " knot " << m << "\nanalytic\n" << J.d_knot[m] << "\nnumeric\n" << num;
      }
    }
  }
}

TEST(So3Segment, AngularAccelerationJacobianMatchesNumeric) {
  for (const Case& c : Cases()) {
    for (double u : kUs) {
      So3Jacobian<kN> J;
      c.knots.Segment(u).AngularAcceleration(&J);
      for (int m = 0; m < kN; ++m) {
        const Eigen::Matrix3d num = test::NumericJacobian3<3>([&](const Eigen::Vector3d& d) -> Eigen::Vector3d {
          return c.knots.Perturbed(u, m, d).AngularAcceleration();
        });
        EXPECT_LT((J.d_knot[m] - num).cwiseAbs().maxCoeff(), Tolerance(J.d_knot[m]))
            << c.name << " u=" << u << " knot " << m << "\nanalytic\n" << J.d_knot[m] << "\nnumeric\n" << num;
      }
    }
  }
}

TEST(So3Segment, AngularVelocityIsTheTimeDerivativeOfRotation) {
  const double h = 1e-6;  // in u
  for (const Case& c : Cases()) {
    for (double u : kUs) {
      const Eigen::Quaterniond r = c.knots.Segment(u).Rotation();
      // w = R^T dR/dt  =>  w ~ (Log(R^-1 R(u+h)) - Log(R^-1 R(u-h))) / (2 h dt).
      const Eigen::Vector3d num = (so3::Minus(c.knots.Segment(u + h).Rotation(), r) -
                                   so3::Minus(c.knots.Segment(u - h).Rotation(), r)) /
                                  (2.0 * h * kDt);
      const Eigen::Vector3d w = c.knots.Segment(u).AngularVelocity();
      EXPECT_LT((w - num).norm(), 1e-6 * std::max(1.0, w.norm())) << c.name << " u=" << u;
    }
  }
}

TEST(So3Segment, AngularAccelerationIsTheTimeDerivativeOfAngularVelocity) {
  const double h = 1e-6;
  for (const Case& c : Cases()) {
    for (double u : kUs) {
      const Eigen::Vector3d num =
          (c.knots.Segment(u + h).AngularVelocity() - c.knots.Segment(u - h).AngularVelocity()) / (2.0 * h * kDt);
      const Eigen::Vector3d a = c.knots.Segment(u).AngularAcceleration();
      EXPECT_LT((a - num).norm(), 1e-6 * std::max(1.0, a.norm())) << c.name << " u=" << u;
    }
  }
}

TEST(So3Segment, InterpolatesTheKnotsCumulatively) {
  // At u = 0 a cubic cumulative spline is R_0 Exp(5/6 d_1) Exp(1/6 d_2); zero motion gives zero rates.
  std::mt19937 rng(32);
  const Knots k = MakeKnots(rng, {0.4, 0.8, 1.2});
  const Eigen::Vector3d d1 = so3::Minus(k.q[1], k.q[0]);
  const Eigen::Vector3d d2 = so3::Minus(k.q[2], k.q[1]);
  const Eigen::Quaterniond expected = k.q[0] * so3::Exp((5.0 / 6.0 * d1).eval()) * so3::Exp((1.0 / 6.0 * d2).eval());
  EXPECT_LT(so3::Minus(k.Segment(0.0).Rotation(), expected).norm(), 1e-14);

  Knots still;
  still.q.fill(k.q[0]);
  EXPECT_LT(so3::Minus(still.Segment(0.42).Rotation(), k.q[0]).norm(), 1e-15);
  EXPECT_LT(still.Segment(0.42).AngularVelocity().norm(), 1e-15);
  EXPECT_LT(still.Segment(0.42).AngularAcceleration().norm(), 1e-15);
}

TEST(So3Segment, ValuesAgreeWithSingleQueries) {
  std::mt19937 rng(33);
  const Knots k = MakeKnots(rng, {0.5, 1.1, 0.2});
  const So3Segment<kN> s = k.Segment(0.6);
  Eigen::Quaterniond r;
  Eigen::Vector3d w, a;
  s.Values(&r, &w, &a);
  EXPECT_LT(so3::Minus(r, s.Rotation()).norm(), 1e-15);
  EXPECT_LT((w - s.AngularVelocity()).norm(), 1e-13);
  EXPECT_LT((a - s.AngularAcceleration()).norm(), 1e-10);
}

}  // namespace
}  // namespace clic::spline
