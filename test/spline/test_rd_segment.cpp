#include "clic/spline/rd_segment.h"

#include <gtest/gtest.h>

#include <array>

#include "support/numeric.h"

namespace clic::spline {
namespace {

constexpr int kN = 4;
constexpr double kDt = 0.03;

struct Knots {
  std::array<Eigen::Vector3d, kN> p;
  RdSegment<kN> Segment(double u) const {
    std::array<const double*, kN> ptr;
    for (int m = 0; m < kN; ++m) ptr[m] = p[m].data();
    return RdSegment<kN>(ptr.data(), u, 1.0 / kDt);
  }
};

Knots RandomKnots(std::mt19937& rng) {
  Knots k;
  for (auto& p : k.p) p = test::RandomVector(rng, 2.0);
  return k;
}

const std::vector<double> kUs = {0.0, 1e-9, 0.31, 0.5, 0.77, 1.0 - 1e-9, 1.0};

TEST(RdSegment, JacobiansOfEveryDerivativeMatchNumeric) {
  std::mt19937 rng(41);
  for (int trial = 0; trial < 5; ++trial) {
    const Knots k = RandomKnots(rng);
    for (double u : kUs) {
      for (int order = 0; order <= 3; ++order) {
        RdJacobian<kN> J;
        k.Segment(u).Evaluate(order, &J);
        for (int m = 0; m < kN; ++m) {
          const Eigen::Matrix3d num = test::NumericJacobian3<3>([&](const Eigen::Vector3d& d) -> Eigen::Vector3d {
            Knots kk = k;
            kk.p[m] += d;
            return kk.Segment(u).Evaluate(order);
          });
          const Eigen::Matrix3d ana = J.weight[m] * Eigen::Matrix3d::Identity();
          EXPECT_LT((ana - num).cwiseAbs().maxCoeff(), 1e-6 * std::max(1.0, std::abs(J.weight[m])))
              << "u=" << u << " order " << order << " knot " << m;
        }
      }
    }
  }
}

TEST(RdSegment, EachDerivativeIsTheTimeDerivativeOfTheOneBelow) {
  std::mt19937 rng(42);
  const double h = 1e-6;  // in u
  for (int trial = 0; trial < 5; ++trial) {
    const Knots k = RandomKnots(rng);
    for (double u : kUs) {
      for (int order = 1; order <= 3; ++order) {
        const Eigen::Vector3d num =
            (k.Segment(u + h).Evaluate(order - 1) - k.Segment(u - h).Evaluate(order - 1)) / (2.0 * h * kDt);
        const Eigen::Vector3d ana = k.Segment(u).Evaluate(order);
        EXPECT_LT((ana - num).norm(), 1e-6 * std::max(1.0, ana.norm())) << "u=" << u << " order " << order;
      }
    }
  }
}

TEST(RdSegment, NamedQueriesAreTheDerivatives) {
  std::mt19937 rng(43);
  const Knots k = RandomKnots(rng);
  const RdSegment<kN> s = k.Segment(0.4);
  EXPECT_EQ(s.Position(), s.Evaluate(0));
  EXPECT_EQ(s.Velocity(), s.Evaluate(1));
  EXPECT_EQ(s.Acceleration(), s.Evaluate(2));
  EXPECT_EQ(s.Jerk(), s.Evaluate(3));
  // A cubic has constant jerk within a segment.
  EXPECT_LT((k.Segment(0.1).Jerk() - k.Segment(0.9).Jerk()).norm(), 1e-9 * k.Segment(0.1).Jerk().norm());
}

}  // namespace
}  // namespace clic::spline
