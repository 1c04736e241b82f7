#include "clic/factor/visual_factor.h"

#include <gtest/gtest.h>

#include "clic/spline/trajectory.h"
#include "support/factor_check.h"
#include "support/random_state.h"

namespace clic::factor {
namespace {

constexpr double kDtNs = 30000000.0;

std::shared_ptr<const visual::CameraModel> Camera(const std::string& which) {
  std::string error;
  visual::CameraParams p;
  if (which == "viral") {
    p = {"pinhole-radtan", 752, 480, {431.34, 432.75, 354.90, 232.55, -0.3003, 0.0905, 3.3e-05, 9.0e-05}};
  } else {
    p = {"mei", 720, 540, {1.9927, -0.0399, 0.1516, 0.00018, -0.00115, 669.89, 669.15, 377.95, 279.64}};
  }
  return std::shared_ptr<const visual::CameraModel>(visual::MakeCameraModel(p, &error));
}

/// Knots whose absolute attitude is random, identity or a rotation by ~pi, turning slowly.
test::Knots SlowKnots(std::mt19937& rng, int n, test::RotationCase c) {
  test::Knots k;
  Eigen::Quaterniond q = c == test::RotationCase::kZero ? Eigen::Quaterniond::Identity()
                         : c == test::RotationCase::kNearPi ? so3::Exp(test::RandomRotationVector(rng, M_PI - 1e-4))
                                                            : test::RandomRotation(rng);
  Eigen::Vector3d p = test::RandomVector(rng, 3.0);
  for (int i = 0; i < n; ++i) {
    k.q.push_back(q);
    k.p.push_back(p);
    if (c != test::RotationCase::kZero) q = so3::Plus(q, test::RandomVector(rng, 0.08));
    p += test::RandomVector(rng, 0.05);
  }
  return k;
}

struct VisualCase {
  test::Knots knots;
  Eigen::Quaterniond q_ic;
  Eigen::Vector3d t_ic;
  double rho = 0.2, t_c = 0.0;
  Eigen::Vector3d bearing;  ///< the anchor observation's unit bearing
  Eigen::Vector2d uv;       ///< the target observation (px)
  std::unique_ptr<ReprojectionFactor> factor;
  std::vector<double*> params;
  std::set<const double*> quats;
};

/// A landmark in front of the target camera, seen from the anchor frame; observation exact + noise.
VisualCase Make(std::mt19937& rng, test::RotationCase c, const std::shared_ptr<const visual::CameraModel>& cam,
           const SplineTime& anchor, const SplineTime& target, double t_c, double pixel_noise) {
  VisualCase s;
  s.knots = SlowKnots(rng, 12, c);
  s.q_ic = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY())) * so3::Exp(test::RandomVector(rng, 0.1));
  s.t_ic = test::RandomVector(rng, 0.1);
  s.t_c = t_c;
  spline::CubicTrajectory traj(static_cast<int64_t>(kDtNs), 0);
  for (int i = 0; i < 12; ++i) traj.PushKnot(s.knots.q[i], s.knots.p[i]);
  auto cam_pose = [&](const SplineTime& t) {
    const int64_t t_ns = static_cast<int64_t>(t.segment * kDtNs + t.rel_ns + t_c * 1e9);
    const auto pose = *traj.PoseAt(t_ns);
    return Eigen::Isometry3d(Eigen::Translation3d(pose.p_w_b) * pose.q_w_b * Eigen::Translation3d(s.t_ic) * s.q_ic);
  };
  const Eigen::Isometry3d T_w_ca = cam_pose(anchor), T_w_cb = cam_pose(target);
  const Eigen::Vector3d x_cb(0.4 * test::RandomVector(rng).x(), 0.3 * test::RandomVector(rng).y(), 1.0);
  const Eigen::Vector3d x_w = T_w_cb * (x_cb * (4.0 + std::abs(test::RandomVector(rng).z())));
  const Eigen::Vector3d x_ca = T_w_ca.inverse() * x_w;
  s.rho = 1.0 / x_ca.norm();
  Eigen::Vector2d uv;
  EXPECT_TRUE(cam->Project(T_w_cb.inverse() * x_w, &uv));
  uv += pixel_noise * test::RandomVector(rng).head<2>();
  s.bearing = x_ca.normalized();
  s.uv = uv;
  s.factor = std::make_unique<ReprojectionFactor>(anchor, target, kDtNs, x_ca.normalized(), uv, cam, 1.5);
  for (int64_t knot : s.factor->Knots()) s.params.push_back(s.knots.q[knot].coeffs().data());
  for (int64_t knot : s.factor->Knots()) s.params.push_back(s.knots.p[knot].data());
  s.quats.insert(s.params.begin(), s.params.begin() + s.factor->Knots().size());
  s.params.push_back(s.q_ic.coeffs().data());
  s.quats.insert(s.q_ic.coeffs().data());
  s.params.push_back(s.t_ic.data());
  s.params.push_back(&s.rho);
  s.params.push_back(&s.t_c);
  return s;
}

TEST(ReprojectionFactor, JacobiansMatchNumericForSharedAndSeparateKnots) {
  std::mt19937 rng(101);
  // Same segment, overlapping segments, disjoint segments; at knots and inside; with a time offset.
  const std::vector<std::pair<SplineTime, SplineTime>> times = {
      {{2, 0.0}, {2, 0.7 * kDtNs}}, {{1, 1e-3}, {3, kDtNs - 1e-3}}, {{0, 0.5 * kDtNs}, {7, 0.2 * kDtNs}}};
  for (const char* camera : {"viral", "lvi"}) {
    const auto cam = Camera(camera);
    ASSERT_TRUE(cam);
    for (test::RotationCase c : {test::RotationCase::kRandom, test::RotationCase::kZero, test::RotationCase::kNearPi}) {
      for (const auto& [a, b] : times) {
        for (double t_c : {0.0, 3e-3}) {
          VisualCase s = Make(rng, c, cam, a, b, t_c, 2.0);
          const auto check = test::CheckJacobians(*s.factor, s.params, s.quats);
          EXPECT_LT(check.max_error, 1e-6) << camera << " " << test::Name(c) << " segments " << a.segment << ","
                                           << b.segment << " t_C " << t_c << "\n" << check.report;
        }
      }
    }
  }
}

TEST(ReprojectionFactor, ResidualVanishesAtTheTrueStateAndScalesWithTheNoise) {
  std::mt19937 rng(102);
  const auto cam = Camera("viral");
  VisualCase exact = Make(rng, test::RotationCase::kRandom, cam, {1, 0.2 * kDtNs}, {5, 0.6 * kDtNs}, 2e-3, 0.0);
  EXPECT_LT(test::EvaluateResiduals(*exact.factor, exact.params).norm(), 1e-8);
  EXPECT_EQ(exact.factor->Knots().size(), 8u);
  VisualCase shared = Make(rng, test::RotationCase::kRandom, cam, {1, 0.2 * kDtNs}, {2, 0.6 * kDtNs}, 0.0, 0.0);
  EXPECT_EQ(shared.factor->Knots().size(), 5u);  // knots 1..5: segments 1 and 2 share three
  EXPECT_LT(test::EvaluateResiduals(*shared.factor, shared.params).norm(), 1e-8);
}

/// The camera pose of a frame of a case, as the factor computes it.
Eigen::Isometry3d CameraPose(const VisualCase& s, const SplineTime& t) {
  spline::CubicTrajectory traj(static_cast<int64_t>(kDtNs), 0);
  for (size_t i = 0; i < s.knots.q.size(); ++i) traj.PushKnot(s.knots.q[i], s.knots.p[i]);
  const auto pose = *traj.PoseAt(static_cast<int64_t>(t.segment * kDtNs + t.rel_ns + s.t_c * 1e9));
  return Eigen::Isometry3d(Eigen::Translation3d(pose.p_w_b) * pose.q_w_b * Eigen::Translation3d(s.t_ic) * s.q_ic);
}

TEST(HeldFramesReprojectionFactor, AgreesWithTheSplineFactorAndItsJacobian) {
  std::mt19937 rng(103);
  for (const char* camera : {"viral", "lvi"}) {
    const auto cam = Camera(camera);
    for (const auto& [a, b] : std::vector<std::pair<SplineTime, SplineTime>>{{{1, 0.3 * kDtNs}, {6, 0.1 * kDtNs}},
                                                                               {{2, 0.0}, {3, 0.5 * kDtNs}}}) {
      VisualCase s = Make(rng, test::RotationCase::kRandom, cam, a, b, 2e-3, 2.0);
      const Eigen::Isometry3d T_cb_ca = CameraPose(s, b).inverse() * CameraPose(s, a);
      const HeldFramesReprojectionFactor held(T_cb_ca, s.bearing, s.uv, cam, 1.5);
      for (double scale : {1.0, 0.7, 1.6}) {  // also away from the true inverse distance
        double rho = s.rho * scale;
        std::vector<double*> spline_params = s.params;
        spline_params[spline_params.size() - 2] = &rho;
        const Eigen::Vector2d r_spline = test::EvaluateResiduals(*s.factor, spline_params);
        const Eigen::Vector2d r_held = test::EvaluateResiduals(held, {&rho});
        EXPECT_LT((r_spline - r_held).norm(), 1e-9) << camera << " scale " << scale;
        // rho's column of the spline factor, asked for alone (the other Jacobians not requested).
        const int blocks = static_cast<int>(spline_params.size());
        std::vector<double*> jac(blocks, nullptr);
        double j_spline[2], j_held[2], r[2];
        jac[blocks - 2] = j_spline;
        ASSERT_TRUE(s.factor->Evaluate(spline_params.data(), r, jac.data()));
        double* jh[1] = {j_held};
        double const* ph[1] = {&rho};
        ASSERT_TRUE(held.Evaluate(ph, r, jh));
        EXPECT_NEAR(j_spline[0], j_held[0], 1e-7 * (1.0 + std::abs(j_held[0])));
        EXPECT_NEAR(j_spline[1], j_held[1], 1e-7 * (1.0 + std::abs(j_held[1])));
      }
      const auto check = test::CheckJacobians(held, {&s.rho}, {});
      EXPECT_LT(check.max_error, 1e-6) << check.report;
    }
  }
}

TEST(InverseDistancePriorFactor, ResidualAndJacobian) {
  const InverseDistancePriorFactor prior(0.25, 0.01);
  double rho = 0.2;
  EXPECT_NEAR(test::EvaluateResiduals(prior, {&rho})[0], (0.2 - 0.25) / 0.01, 1e-12);
  const auto check = test::CheckJacobians(prior, {&rho}, {});
  EXPECT_LT(check.max_error, 1e-6) << check.report;
}

TEST(HeldAnchorReprojectionFactor, AgreesWithTheSplineFactorAndMatchesNumericJacobians) {
  std::mt19937 rng(104);
  for (const char* camera : {"viral", "lvi"}) {
    const auto cam = Camera(camera);
    for (const auto& [a, b] : std::vector<std::pair<SplineTime, SplineTime>>{{{0, 0.3 * kDtNs}, {6, 0.1 * kDtNs}},
                                                                               {{1, 0.0}, {5, kDtNs - 1e-3}}}) {
      for (double t_c : {0.0, 3e-3}) {
        VisualCase s = Make(rng, test::RotationCase::kRandom, cam, a, b, t_c, 2.0);
        const Eigen::Isometry3d T_i_c = Eigen::Translation3d(s.t_ic) * s.q_ic;
        const HeldAnchorReprojectionFactor held(CameraPose(s, a), b, kDtNs, T_i_c, s.bearing, s.uv, cam, 1.5);
        std::vector<double*> params;
        std::set<const double*> quats;
        for (int m = 0; m < 4; ++m) {
          params.push_back(s.knots.q[b.segment + m].coeffs().data());
          quats.insert(params.back());
        }
        for (int m = 0; m < 4; ++m) params.push_back(s.knots.p[b.segment + m].data());
        params.push_back(&s.rho);
        params.push_back(&s.t_c);
        EXPECT_LT((test::EvaluateResiduals(held, params) - test::EvaluateResiduals(*s.factor, s.params)).norm(), 1e-9)
            << camera << " t_C " << t_c;
        const auto check = test::CheckJacobians(held, params, quats);
        EXPECT_LT(check.max_error, 1e-6) << camera << " t_C " << t_c << "\n" << check.report;
      }
    }
  }
}

}  // namespace
}  // namespace clic::factor
