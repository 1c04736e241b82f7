#include "clic/spline/basis.h"

#include <gtest/gtest.h>

#include <random>

namespace clic::spline {
namespace {

TEST(Basis, CubicCumulativeMatrixIsThePapersEq5) {
  // Paper Eq. (5), printed there transposed: lambda = M~ [1 u u^2 u^3]^T.
  Eigen::Matrix4d expected;
  expected << 6, 0, 0, 0,  //
      5, 3, -3, 1,         //
      1, 3, 3, -2,         //
      0, 0, 0, 1;
  expected /= 6.0;
  EXPECT_LT((Basis<4>::Cumulative() - expected).norm(), 1e-15);
}

TEST(Basis, CubicBlendingMatrixIsTheUniformBSpline) {
  // b_0 = (1-u)^3/6, b_1 = (3u^3 - 6u^2 + 4)/6, b_2 = (-3u^3 + 3u^2 + 3u + 1)/6, b_3 = u^3/6.
  Eigen::Matrix4d expected;
  expected << 1, -3, 3, -1,  //
      4, 0, -6, 3,           //
      1, 3, 3, -3,           //
      0, 0, 0, 1;
  expected /= 6.0;
  EXPECT_LT((Basis<4>::Blending() - expected).norm(), 1e-15);
}

template <int N>
void CheckPartitionOfUnityAndContinuity() {
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> dist(0.0, 1.0);
  for (int i = 0; i < 20; ++i) {
    const double u = dist(rng);
    EXPECT_NEAR(Basis<N>::Weights(u, 0, 1.0).sum(), 1.0, 1e-14);
    for (int k = 1; k < N; ++k) EXPECT_NEAR(Basis<N>::Weights(u, k, 1.0).sum(), 0.0, 1e-12);
    EXPECT_NEAR(Basis<N>::CumulativeWeights(u, 0, 1.0)(0), 1.0, 1e-15);
  }
  // C^(N-2) continuity: segment s at u = 1 equals segment s+1 at u = 0, weights shifted by one knot.
  for (int k = 0; k <= N - 2; ++k) {
    const auto end = Basis<N>::Weights(1.0, k, 1.0);
    const auto start = Basis<N>::Weights(0.0, k, 1.0);
    EXPECT_NEAR(end(0), 0.0, 1e-14) << "k " << k;
    for (int m = 1; m < N; ++m) EXPECT_NEAR(end(m), start(m - 1), 1e-13) << "k " << k << " m " << m;
    EXPECT_NEAR(start(N - 1), 0.0, 1e-14);
  }
}

TEST(Basis, PartitionOfUnityAndContinuityForSeveralOrders) {
  CheckPartitionOfUnityAndContinuity<2>();
  CheckPartitionOfUnityAndContinuity<3>();
  CheckPartitionOfUnityAndContinuity<4>();
  CheckPartitionOfUnityAndContinuity<5>();
  CheckPartitionOfUnityAndContinuity<6>();
}

TEST(Basis, DerivativeWeightsMatchNumericDifferentiation) {
  const double inv_dt = 1.0 / 0.03;
  const double h = 1e-6;  // in u
  for (double u : {0.0 + 2 * h, 0.25, 0.5, 0.9, 1.0 - 2 * h}) {
    for (int k = 1; k <= 3; ++k) {
      const Eigen::Vector4d num = (Basis<4>::Weights(u + h, k - 1, inv_dt) -
                                   Basis<4>::Weights(u - h, k - 1, inv_dt)) /
                                  (2.0 * h) * inv_dt;
      const Eigen::Vector4d ana = Basis<4>::Weights(u, k, inv_dt);
      EXPECT_LT((num - ana).cwiseAbs().maxCoeff(), 1e-6 * std::max(1.0, ana.cwiseAbs().maxCoeff()))
          << "u " << u << " k " << k;
    }
  }
}

TEST(Basis, PowersOfDerivativeOrderBeyondDegreeVanish) {
  EXPECT_EQ(Basis<4>::Powers(0.7, 4), Eigen::Vector4d::Zero());
  EXPECT_EQ(Basis<4>::Powers(0.5, 0), Eigen::Vector4d(1.0, 0.5, 0.25, 0.125));
  EXPECT_EQ(Basis<4>::Powers(0.5, 2), Eigen::Vector4d(0.0, 0.0, 2.0, 3.0));
}

}  // namespace
}  // namespace clic::spline
