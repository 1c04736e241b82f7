#include "clic/factor/marginalization.h"

#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include <stdexcept>

#include "clic/factor/loss.h"
#include "clic/factor/pose_factors.h"
#include "clic/factor/so3_manifold.h"
#include "support/factor_check.h"
#include "support/random_state.h"

namespace clic::factor {
namespace {

/// r = sum_i A_i x_i - z: a linear-Gaussian factor on 2-D blocks.
class LinearFactor : public ceres::CostFunction {
 public:
  LinearFactor(std::vector<Eigen::Matrix2d> A, Eigen::Vector2d z) : A_(std::move(A)), z_(std::move(z)) {
    set_num_residuals(2);
    for (size_t i = 0; i < A_.size(); ++i) mutable_parameter_block_sizes()->push_back(2);
  }
  bool Evaluate(double const* const* x, double* residuals, double** jacobians) const override {
    Eigen::Vector2d r = -z_;
    for (size_t i = 0; i < A_.size(); ++i) r += A_[i] * Eigen::Map<const Eigen::Vector2d>(x[i]);
    residuals[0] = r[0];
    residuals[1] = r[1];
    if (!jacobians) return true;
    for (size_t i = 0; i < A_.size(); ++i) {
      if (!jacobians[i]) continue;
      Eigen::Map<Eigen::Matrix<double, 2, 2, Eigen::RowMajor>> J(jacobians[i]);
      J = A_[i];
    }
    return true;
  }

 private:
  std::vector<Eigen::Matrix2d> A_;
  Eigen::Vector2d z_;
};

Eigen::Matrix2d RandomMatrix(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-0.4, 0.4);
  Eigen::Matrix2d m;
  m << 1.0 + u(rng), u(rng), u(rng), 1.0 + u(rng);
  return m;
}

Eigen::Matrix2d RandomMatrixFixed() {
  Eigen::Matrix2d m;
  m << 1.1, -0.3, 0.2, 0.8;
  return m;
}

void Solve(ceres::Problem* problem) {
  ceres::Solver::Options o;
  o.linear_solver_type = ceres::DENSE_QR;
  o.max_num_iterations = 50;
  o.function_tolerance = 1e-20;
  o.gradient_tolerance = 1e-20;
  o.parameter_tolerance = 1e-20;
  ceres::Solver::Summary summary;
  ceres::Solve(o, problem, &summary);
}

TEST(Marginalization, SolvingWithThePriorEqualsSolvingEverything) {
  // A chain x0 - x1 - ... - x5 of 2-D states with odometry, absolute and one long-range factor.
  std::mt19937 rng(121);
  std::srand(121);
  constexpr int kStates = 6;
  std::vector<std::unique_ptr<LinearFactor>> factors;
  std::vector<std::vector<int>> uses;
  auto add = [&](std::vector<int> ids) {
    std::vector<Eigen::Matrix2d> A;
    for (size_t k = 0; k < ids.size(); ++k) A.push_back(RandomMatrix(rng) * (k == 0 ? -1.0 : 1.0));
    factors.push_back(std::make_unique<LinearFactor>(A, Eigen::Vector2d::Random()));
    uses.push_back(ids);
  };
  add({0});
  for (int i = 0; i + 1 < kStates; ++i) add({i, i + 1});
  add({0, 3});
  add({1, 4});
  add({5});
  // Everything at once.
  std::vector<Eigen::Vector2d> full(kStates, Eigen::Vector2d::Zero());
  {
    ceres::Problem::Options po;
    po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    for (size_t f = 0; f < factors.size(); ++f) {
      std::vector<double*> blocks;
      for (int id : uses[f]) blocks.push_back(full[id].data());
      problem.AddResidualBlock(factors[f].get(), nullptr, blocks);
    }
    Solve(&problem);
  }
  // Marginalize x0 and x1 (linearized at an arbitrary point: the model is exact for linear factors).
  std::vector<Eigen::Vector2d> x(kStates);
  for (auto& v : x) v = Eigen::Vector2d::Random() * 3.0;
  Marginalizer marg;
  std::vector<size_t> rest;
  for (size_t f = 0; f < factors.size(); ++f) {
    std::vector<double*> blocks;
    bool touches = false;
    for (int id : uses[f]) {
      blocks.push_back(x[id].data());
      touches |= id <= 1;
    }
    if (touches) marg.AddFactor(factors[f].get(), nullptr, blocks);
    else rest.push_back(f);
  }
  Conditional conditional;
  std::unique_ptr<PriorFactor> prior = marg.Marginalize({x[0].data(), x[1].data()}, {}, &conditional);
  ASSERT_TRUE(prior);
  EXPECT_EQ(prior->Blocks().size(), 3u);  // x2 (odometry), x3 (long range), x4 (long range)
  ceres::Problem::Options po;
  po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  problem.AddResidualBlock(prior.get(), nullptr, prior->Addresses());
  for (size_t f : rest) {
    std::vector<double*> blocks;
    for (int id : uses[f]) blocks.push_back(x[id].data());
    problem.AddResidualBlock(factors[f].get(), nullptr, blocks);
  }
  Solve(&problem);
  for (int i = 2; i < kStates; ++i) EXPECT_LT((x[i] - full[i]).norm(), 1e-9) << "x" << i;
  // The backward pass: the marginalized states given the solved ones are those of the full solve.
  ASSERT_EQ(conditional.gone.size(), 2u);
  Eigen::VectorXd dx_kept(conditional.KeptTangentSize());
  int offset = 0;
  for (const PriorBlock& b : conditional.kept) {
    BlockMinus(b, b.address, dx_kept.data() + offset);
    offset += b.TangentSize();
  }
  const Eigen::VectorXd dx_gone = conditional.Gone(dx_kept);
  for (int i = 0; i < 2; ++i) {
    const PriorBlock& b = conditional.gone[static_cast<size_t>(i)];
    ASSERT_EQ(b.address, x[i].data());
    EXPECT_GT((x[i] - full[i]).norm(), 1e-3) << "x" << i << " should still be at its linearization point";
    BlockPlus(b, dx_gone.data() + 2 * i, b.address);
    EXPECT_LT((x[i] - full[i]).norm(), 1e-9) << "x" << i;
  }
}

TEST(Marginalization, AConditionalOnlyFactorChangesTheConditionalNotThePrior) {
  // x0 - x1 - x2: x0 is marginalized; an extra factor on x0 enters the conditional only.
  std::mt19937 rng(7);
  std::srand(7);
  std::vector<Eigen::Vector2d> x(3);
  for (auto& v : x) v = Eigen::Vector2d::Random();
  LinearFactor f01({-RandomMatrix(rng), RandomMatrix(rng)}, Eigen::Vector2d::Random());
  LinearFactor f02({-RandomMatrix(rng), RandomMatrix(rng)}, Eigen::Vector2d::Random());
  LinearFactor f0({RandomMatrix(rng)}, Eigen::Vector2d::Random());
  Marginalizer plain, with_extra, all;
  for (Marginalizer* m : {&plain, &with_extra, &all}) {
    m->AddFactor(&f01, nullptr, {x[0].data(), x[1].data()});
    m->AddFactor(&f02, nullptr, {x[0].data(), x[2].data()});
  }
  with_extra.AddConditionalFactor(&f0, nullptr, {x[0].data()});
  all.AddFactor(&f0, nullptr, {x[0].data()});
  Conditional c_plain, c_extra, c_all;
  const auto p_plain = plain.Marginalize({x[0].data()}, {}, &c_plain);
  const auto p_extra = with_extra.Marginalize({x[0].data()}, {}, &c_extra);
  const auto p_all = all.Marginalize({x[0].data()}, {}, &c_all);
  ASSERT_TRUE(p_plain && p_extra && p_all);
  const Eigen::MatrixXd H_plain = p_plain->SqrtInformation().transpose() * p_plain->SqrtInformation();
  const Eigen::MatrixXd H_extra = p_extra->SqrtInformation().transpose() * p_extra->SqrtInformation();
  const Eigen::MatrixXd H_all = p_all->SqrtInformation().transpose() * p_all->SqrtInformation();
  EXPECT_LT((H_extra - H_plain).norm(), 1e-9);  // the prior ignores it
  EXPECT_GT((H_all - H_plain).norm(), 1e-3);    // (it would change the prior)
  EXPECT_LT((c_extra.gain - c_all.gain).norm(), 1e-9);  // the conditional has it
  EXPECT_LT((c_extra.offset - c_all.offset).norm(), 1e-9);
  EXPECT_GT((c_extra.gain - c_plain.gain).norm(), 1e-3);
}

// A prior whose offset, information and blocks disagree in size is refused (a first-window prior
// of 8 tangent dimensions once came with an offset of 6: two of its rows were silently dropped).
TEST(PriorFactor, SizesThatDisagreeAreRefused) {
  Eigen::Vector3d a = Eigen::Vector3d::Zero();
  Eigen::Vector2d b = Eigen::Vector2d::Zero();
  const std::vector<PriorBlock> blocks = {{a.data(), BlockKind::kEuclidean, 3, {0.0, 0.0, 0.0}},
                                          {b.data(), BlockKind::kEuclidean, 2, {0.0, 0.0}}};
  EXPECT_NO_THROW(PriorFactor(blocks, Eigen::MatrixXd::Identity(5, 5), Eigen::VectorXd::Zero(5)));
  EXPECT_THROW(PriorFactor(blocks, Eigen::MatrixXd::Identity(5, 5), Eigen::VectorXd::Zero(3)), std::invalid_argument);
  EXPECT_THROW(PriorFactor(blocks, Eigen::MatrixXd::Identity(3, 3), Eigen::VectorXd::Zero(3)), std::invalid_argument);
}

TEST(PriorFactor, DiffuseAddsTheRandomWalkToTheBlocksCovarianceAndKeepsTheMean) {
  std::mt19937 rng(7);
  Eigen::Vector3d a = Eigen::Vector3d::Zero();
  double t = 0.0;
  Eigen::Vector2d b = Eigen::Vector2d::Zero();
  const std::vector<PriorBlock> blocks = {{a.data(), BlockKind::kEuclidean, 3, {0.0, 0.0, 0.0}},
                                          {&t, BlockKind::kEuclidean, 1, {0.0}},
                                          {b.data(), BlockKind::kEuclidean, 2, {0.0, 0.0}}};
  Eigen::MatrixXd S(7, 6);
  for (int i = 0; i < S.size(); ++i) S.data()[i] = std::normal_distribution<double>(0.0, 1.0)(rng);
  S.col(3) *= 50.0;  // a well-known offset next to the others, correlated with them
  Eigen::VectorXd r0(7);
  for (int i = 0; i < r0.size(); ++i) r0[i] = std::normal_distribution<double>(0.0, 1.0)(rng);
  for (double variance : {1e-6, 1e-3, 1.0}) {
    PriorFactor prior(blocks, S, r0);
    ASSERT_TRUE(prior.Diffuse(&t, variance));
    const Eigen::MatrixXd H = S.transpose() * S, H2 = prior.SqrtInformation().transpose() * prior.SqrtInformation();
    Eigen::MatrixXd P_expected = H.inverse();
    P_expected(3, 3) += variance;
    EXPECT_LT((H2.inverse() - P_expected).norm(), 1e-9 * P_expected.norm()) << "variance " << variance;
    const Eigen::VectorXd mean = -H.ldlt().solve(S.transpose() * r0);
    const Eigen::VectorXd mean2 = -H2.ldlt().solve(prior.SqrtInformation().transpose() * prior.Offset());
    EXPECT_LT((mean2 - mean).norm(), 1e-9 * mean.norm()) << "variance " << variance;
  }
  PriorFactor prior(blocks, S, r0);
  EXPECT_FALSE(prior.Diffuse(a.data(), 1e-3));  // not one-dimensional
  double other = 0.0;
  EXPECT_FALSE(prior.Diffuse(&other, 1e-3));  // not in the prior
  EXPECT_EQ(prior.SqrtInformation(), S);
}

TEST(Marginalization, BlockPlusUndoesBlockMinus) {
  const Eigen::Quaterniond q0 = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, -1).normalized()));
  const Eigen::Quaterniond q = q0 * Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d(-1, 0.5, 2).normalized()));
  const PriorBlock bq{nullptr, BlockKind::kQuaternion, 4, {q0.x(), q0.y(), q0.z(), q0.w()}};
  Eigen::Vector3d dq;
  BlockMinus(bq, q.coeffs().data(), dq.data());
  EXPECT_NEAR(dq.norm(), 0.3, 1e-12);
  Eigen::Quaterniond back;
  BlockPlus(bq, dq.data(), back.coeffs().data());
  EXPECT_LT(back.angularDistance(q), 1e-12);
  const PriorBlock be{nullptr, BlockKind::kEuclidean, 3, {1.0, -2.0, 0.5}};
  const Eigen::Vector3d p(0.2, 0.3, 0.4);
  Eigen::Vector3d dp;
  BlockMinus(be, p.data(), dp.data());
  EXPECT_LT((dp - Eigen::Vector3d(-0.8, 2.3, -0.1)).norm(), 1e-15);
  Eigen::Vector3d p_back;
  BlockPlus(be, dp.data(), p_back.data());
  EXPECT_LT((p_back - p).norm(), 1e-15);
}

/// Numeric Gauss-Newton H, b (tangent space) of a set of factors over `order` blocks.
void NumericNormalEquations(const std::vector<std::pair<const ceres::CostFunction*, std::vector<double*>>>& factors,
                            const std::vector<double*>& order, const std::set<const double*>& quats, Eigen::MatrixXd* H,
                            Eigen::VectorXd* b) {
  std::map<const double*, int> offset;
  int n = 0;
  for (double* x : order) {
    offset[x] = n;
    n += quats.count(x) ? 3 : 3;  // every block of these tests has tangent size 3
  }
  *H = Eigen::MatrixXd::Zero(n, n);
  *b = Eigen::VectorXd::Zero(n);
  const So3Manifold manifold;
  for (const auto& [cost, blocks] : factors) {
    const Eigen::VectorXd r0 = test::EvaluateResiduals(*cost, blocks);
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(r0.size(), n);
    for (double* x : blocks) {
      const int size = quats.count(x) ? 4 : 3;
      std::vector<double> saved(x, x + size);
      for (int k = 0; k < 3; ++k) {
        Eigen::VectorXd r[2];
        for (int s = 0; s < 2; ++s) {
          const double h = s == 0 ? 1e-6 : -1e-6;
          if (quats.count(x)) {
            const Eigen::Vector3d d = Eigen::Vector3d::Unit(k) * h;
            manifold.Plus(saved.data(), d.data(), x);
          } else {
            std::copy(saved.begin(), saved.end(), x);
            x[k] += h;
          }
          r[s] = test::EvaluateResiduals(*cost, blocks);
        }
        std::copy(saved.begin(), saved.end(), x);
        J.col(offset[x] + k) += (r[0] - r[1]) / 2e-6;
      }
    }
    *H += J.transpose() * J;
    *b += J.transpose() * r0;
  }
}

TEST(Marginalization, PriorReproducesTheMarginalizedQuadraticModelOnTheManifold) {
  // Spline knots (quaternion + position blocks) tied by absolute and relative pose factors.
  std::mt19937 rng(122);
  test::Knots k = test::RandomKnots(rng, 8, test::RotationCase::kRandom);
  std::vector<std::unique_ptr<ceres::CostFunction>> owned;
  std::vector<std::pair<const ceres::CostFunction*, std::vector<double*>>> factors;
  auto blocks_of = [&](const std::vector<int64_t>& knots) {
    std::vector<double*> b;
    for (int64_t i : knots) b.push_back(k.q[i].coeffs().data());
    for (int64_t i : knots) b.push_back(k.p[i].data());
    return b;
  };
  Matrix6d info = 10.0 * Matrix6d::Identity();
  for (int s = 0; s < 3; ++s) {
    owned.push_back(std::make_unique<AbsolutePoseFactor>(test::RandomRotation(rng), test::RandomVector(rng), 0.3, 33.3, info));
    factors.push_back({owned.back().get(), blocks_of({s, s + 1, s + 2, s + 3})});
  }
  auto rel = std::make_unique<RelativePoseFactor>(0, 0.5, 4, 0.2, 33.3, test::RandomRotation(rng), test::RandomVector(rng), info);
  factors.push_back({rel.get(), blocks_of(rel->Knots())});
  owned.push_back(std::move(rel));
  std::set<const double*> quats;
  Marginalizer marg;
  for (auto& q : k.q) {
    quats.insert(q.coeffs().data());
    marg.SetQuaternion(q.coeffs().data());
  }
  for (const auto& [cost, blocks] : factors) marg.AddFactor(cost, nullptr, blocks);
  const std::vector<double*> drop = {k.q[0].coeffs().data(), k.p[0].data(), k.q[1].coeffs().data(), k.p[1].data()};
  const auto prior = marg.Marginalize(drop);
  ASSERT_TRUE(prior);
  // The independent model: numeric normal equations over [kept in the prior's order, dropped].
  std::vector<double*> order = prior->Addresses();
  order.insert(order.end(), drop.begin(), drop.end());
  Eigen::MatrixXd H, H_star;
  Eigen::VectorXd b, b_star;
  NumericNormalEquations(factors, order, quats, &H, &b);
  SchurComplement(H, b, static_cast<int>(H.rows()) - 12, &H_star, &b_star);
  const Eigen::MatrixXd& S = prior->SqrtInformation();
  EXPECT_LT((S.transpose() * S - H_star).norm(), 1e-5 * H_star.norm());
  EXPECT_LT((S.transpose() * prior->Offset() - b_star).norm(), 1e-5 * std::max(1.0, b_star.norm()));
  // At the linearization point the prior's residual is r0, and its Jacobians are right anywhere.
  EXPECT_LT((test::EvaluateResiduals(*prior, prior->Addresses()) - prior->Offset()).norm(), 1e-12);
  for (double* x : prior->Addresses()) {
    if (quats.count(x)) {
      Eigen::Map<Eigen::Quaterniond> q(x);
      q = so3::Plus(Eigen::Quaterniond(q), test::RandomVector(rng, 0.3));
    } else {
      Eigen::Map<Eigen::Vector3d>(x) += test::RandomVector(rng, 0.3);
    }
  }
  const auto check = test::CheckJacobians(*prior, prior->Addresses(), quats);
  EXPECT_LT(check.max_error, 1e-6) << check.report;
}

TEST(Marginalization, RobustLossIsLinearizedLikeCeres) {
  // A Huber factor far in its linear region weighs sqrt(rho') = sqrt(scale / |r|).
  Eigen::Vector2d x(5.0, -1.0), y(0.5, 0.2);
  const LinearFactor f({Eigen::Matrix2d::Identity(), Eigen::Matrix2d::Identity() * 2.0}, Eigen::Vector2d(1.0, 3.0));
  ceres::LossFunction* loss = nullptr;
  std::string error;
  ASSERT_TRUE(MakeLoss({"huber", 0.5}, &loss, &error));
  std::unique_ptr<ceres::LossFunction> owned(loss);
  Marginalizer robust, plain;
  robust.AddFactor(&f, loss, {x.data(), y.data()});
  plain.AddFactor(&f, nullptr, {x.data(), y.data()});
  const auto pr = robust.Marginalize({x.data()}), pp = plain.Marginalize({x.data()});
  const double s = test::EvaluateResiduals(f, {x.data(), y.data()}).squaredNorm();
  double rho[3];
  loss->Evaluate(s, rho);
  const Eigen::MatrixXd Hr = pr->SqrtInformation().transpose() * pr->SqrtInformation();
  const Eigen::MatrixXd Hp = pp->SqrtInformation().transpose() * pp->SqrtInformation();
  EXPECT_LT((Hr - rho[1] * Hp).norm(), 1e-12);
}

TEST(Marginalization, NothingMarginalizedKeepsTheFactorsOwnModel) {
  // With no block to eliminate (or held ones only), the prior is the factors' Gauss-Newton model.
  Eigen::Vector2d x(0.3, -1.0), y(0.5, 0.2), held(1.0, 1.0);
  const LinearFactor f({Eigen::Matrix2d::Identity(), Eigen::Matrix2d::Identity() * 2.0}, Eigen::Vector2d(1.0, 3.0));
  const LinearFactor g({RandomMatrixFixed(), Eigen::Matrix2d::Identity()}, Eigen::Vector2d(-0.5, 0.25));
  Marginalizer m;
  m.AddFactor(&f, nullptr, {x.data(), y.data()});
  m.AddFactor(&g, nullptr, {x.data(), held.data()});
  m.SetConstant(held.data());
  const auto prior = m.Marginalize({});
  ASSERT_TRUE(prior);
  // J and r of both factors over (x, y).
  Eigen::Matrix<double, 4, 4> J = Eigen::Matrix<double, 4, 4>::Zero();
  J.block<2, 2>(0, 0) = Eigen::Matrix2d::Identity();
  J.block<2, 2>(0, 2) = 2.0 * Eigen::Matrix2d::Identity();
  J.block<2, 2>(2, 0) = RandomMatrixFixed();
  Eigen::Vector4d r;
  r << test::EvaluateResiduals(f, {x.data(), y.data()}), test::EvaluateResiduals(g, {x.data(), held.data()});
  const Eigen::MatrixXd S = prior->SqrtInformation();
  EXPECT_LT((S.transpose() * S - J.transpose() * J).norm(), 1e-10);
  const Eigen::VectorXd r_prior = test::EvaluateResiduals(*prior, prior->Addresses());
  EXPECT_LT((S.transpose() * r_prior - J.transpose() * r).norm(), 1e-10);
}

TEST(Loss, MakesTheConfiguredLossOrExplainsTheError) {
  ceres::LossFunction* loss = nullptr;
  std::string error;
  EXPECT_TRUE(MakeLoss({"none", 1.0}, &loss, &error));
  EXPECT_EQ(loss, nullptr);
  for (const char* type : {"huber", "cauchy"}) {
    ASSERT_TRUE(MakeLoss({type, 0.5}, &loss, &error)) << error;
    double rho[3];
    loss->Evaluate(1e-4, rho);  // quadratic near zero
    EXPECT_NEAR(rho[0], 1e-4, 1e-6);
    loss->Evaluate(100.0, rho);  // sub-quadratic far out
    EXPECT_LT(rho[0], 20.0);
    delete loss;
  }
  EXPECT_FALSE(MakeLoss({"tukey", 1.0}, &loss, &error));
  EXPECT_NE(error.find("unknown loss 'tukey'"), std::string::npos);
  EXPECT_FALSE(MakeLoss({"huber", 0.0}, &loss, &error));
}

}  // namespace
}  // namespace clic::factor
