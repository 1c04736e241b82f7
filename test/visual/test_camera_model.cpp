#include "clic/visual/camera_model.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "support/numeric.h"

#ifdef CLIC_TEST_WITH_OPENCV
#include <opencv2/calib3d.hpp>
#include <opencv2/ccalib/omnidir.hpp>
#include <opencv2/core.hpp>
#endif

namespace clic::visual {
namespace {

using ::testing::HasSubstr;
using Mat23 = Eigen::Matrix<double, 2, 3>;

// ---------------------------------------------------------------- the calibrations under test

/// NTU VIRAL left camera (Kalibr pinhole-radtan).
CameraParams NtuViral() {
  return {"pinhole-radtan", 752, 480,
          {431.3364265799752, 432.7527965378035, 354.8956286992647, 232.5508916495161, -0.300267420221178,
           0.090544063693053, 3.330220891093334e-05, 8.989607188457415e-05}};
}

/// Newer College (rectified, no distortion).
CameraParams NewerCollege() {
  return {"pinhole", 848, 480, {431.3873911369959, 430.2496176152663, 427.4407802012019, 238.52694867508183}};
}

/// LVI-SAM camera (camodocs MEI); xi > 1.
CameraParams LviSamMei() {
  return {"mei", 720, 540,
          {1.9926618269451453, -0.0399258932468764, 0.15160828121223818, 0.00017756967825777937,
           -0.0011531239076798612, 669.8940458885896, 669.1450614220616, 377.9459252967363, 279.63655686698144}};
}

/// A Kannala-Brandt fisheye with typical coefficients.
CameraParams Fisheye() { return {"equidistant", 640, 480, {380, 380, 320, 240, -0.013, 0.021, -0.017, 0.004}}; }

/// A model and the pixels where its calibration is valid: the image, or for MEI a circle around (u0, v0).
struct Case {
  std::string name;
  std::shared_ptr<CameraModel> model;
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  double valid_radius = 0.0;  // 0: the whole image
  bool Valid(const Eigen::Vector2d& uv) const {
    return model->InImage(uv) && (valid_radius == 0.0 || (uv - centre).norm() <= valid_radius);
  }
};

std::shared_ptr<CameraModel> Make(const CameraParams& params) {
  std::string error;
  std::shared_ptr<CameraModel> model = MakeCameraModel(params, &error);
  EXPECT_NE(model, nullptr) << error;
  return model;
}

std::vector<Case> Cases() {
  const CameraParams mei = LviSamMei();
  return {{"ntu viral pinhole-radtan", Make(NtuViral())},
          {"newer college pinhole", Make(NewerCollege())},
          {"lvi-sam mei", Make(mei), Eigen::Vector2d(mei.intrinsics[7], mei.intrinsics[8]), 320.0},
          {"equidistant", Make(Fisheye())}};
}

/// A grid of pixels over the whole image, edges included (about `n` steps per side), the valid ones.
std::vector<Eigen::Vector2d> PixelGrid(const Case& c, int n = 40) {
  std::vector<Eigen::Vector2d> pixels;
  for (int i = 0; i <= n; ++i) {
    for (int j = 0; j <= n; ++j) {
      const Eigen::Vector2d uv(i * (c.model->Width() - 1.0) / n, j * (c.model->Height() - 1.0) / n);
      if (c.Valid(uv)) pixels.push_back(uv);
    }
  }
  return pixels;
}

/// The farthest valid pixels: image corners (pinhole, equidistant) or the circle's edge (MEI).
std::vector<Eigen::Vector2d> ExtremePixels(const Case& c) {
  if (c.valid_radius > 0.0) {
    std::vector<Eigen::Vector2d> pixels;
    for (int k = 0; k < 16; ++k) {
      const double a = 2.0 * M_PI * k / 16;
      const Eigen::Vector2d uv = c.centre + (c.valid_radius - 1e-6) * Eigen::Vector2d(std::cos(a), std::sin(a));
      if (c.Valid(uv)) pixels.push_back(uv);
    }
    return pixels;
  }
  const double w = c.model->Width() - 1.0, h = c.model->Height() - 1.0;
  return {{0.0, 0.0}, {w, 0.0}, {0.0, h}, {w, h}, {w, 0.5 * h}, {0.5 * w, 0.0}};
}

/// Random points (uniform directions, log-uniform depths in [0.3, 80] m) that project into the valid
/// region, then the hard cases: on and next to the optical axis, and the extreme pixels, lifted.
std::vector<Eigen::Vector3d> TestPoints(const Case& c, std::mt19937& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> log_depth(std::log(0.3), std::log(80.0));
  std::vector<Eigen::Vector3d> points;
  for (int attempt = 0; attempt < 20000 && points.size() < 200; ++attempt) {
    const Eigen::Vector3d p =
        Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized() * std::exp(log_depth(rng));
    Eigen::Vector2d uv;
    if (c.model->Project(p, &uv) && c.Valid(uv)) points.push_back(p);
  }
  EXPECT_EQ(points.size(), 200u) << c.name;
  for (double z : {0.3, 1.0, 25.0}) {
    for (const Eigen::Vector3d& d : {Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(1e-12, -1e-12, 1),
                                     Eigen::Vector3d(3e-9, 1e-9, 1), Eigen::Vector3d(1e-4, 0, 1),
                                     Eigen::Vector3d(-7e-5, 7e-5, 1), Eigen::Vector3d(2e-3, -1e-3, 1)}) {
      points.push_back(z * d);
    }
  }
  for (const Eigen::Vector2d& uv : ExtremePixels(c)) {
    Eigen::Vector3d b;
    EXPECT_TRUE(c.model->Lift(uv, &b)) << c.name << " uv " << uv.transpose();
    for (double depth : {0.5, 10.0}) points.push_back(depth * b);
  }
  return points;
}

/// d uv / d p by central differences with step 1e-6 |p| (or 1e-6 length_scale).
Mat23 NumericJacobian(const CameraModel& model, const Eigen::Vector3d& p, double length_scale = 0.0) {
  return test::NumericJacobian3<2>(
      [&](const Eigen::Vector3d& d) -> Eigen::Vector2d {
        Eigen::Vector2d uv;
        EXPECT_TRUE(model.Project(p + d, &uv)) << "p + d = " << (p + d).transpose();
        return uv;
      },
      1e-6 * (length_scale > 0.0 ? length_scale : p.norm()));
}

/// max |J - J_num| / max |J_num|.
double JacobianError(const Mat23& J, const Mat23& num) {
  return (J - num).cwiseAbs().maxCoeff() / num.cwiseAbs().maxCoeff();
}

// ---------------------------------------------------------------- Jacobians

/// Measured (Release, seed 41): max relative error 2.1e-10 (ntu), 1.5e-10 (newer college), 4.0e-10 (mei),
/// 2.1e-10 (equidistant). The bound 1e-7 leaves room for rounding, not for a wrong term (a wrong p1 term,
/// the smallest coefficient, already gives ~5e-5).
TEST(CameraModel, ProjectJacobianMatchesNumeric) {
  std::mt19937 rng(41);
  for (const Case& c : Cases()) {
    double worst = 0.0;
    for (const Eigen::Vector3d& p : TestPoints(c, rng)) {
      Eigen::Vector2d uv, uv_no_j;
      Mat23 J;
      ASSERT_TRUE(c.model->Project(p, &uv, &J)) << c.name << " p " << p.transpose();
      ASSERT_TRUE(c.model->Project(p, &uv_no_j));
      EXPECT_EQ(uv, uv_no_j) << c.name;
      const Mat23 num = NumericJacobian(*c.model, p);
      const double err = JacobianError(J, num);
      worst = std::max(worst, err);
      EXPECT_LT(err, 1e-7) << c.name << " p " << p.transpose() << "\nanalytic\n" << J << "\nnumeric\n" << num;
    }
    std::printf("[ figures  ] %-26s max relative Jacobian error %.2e\n", c.name.c_str(), worst);
  }
}

/// The projection formulas hold beyond the image too: MEI and equidistant points behind the image plane,
/// up to the fisheye's theta -> pi (where uv varies on the scale of r = |(X, Y)|, so the step follows r).
TEST(CameraModel, ProjectJacobianMatchesNumericBeyondNinetyDegrees) {
  const std::shared_ptr<CameraModel> mei = Make(LviSamMei()), fisheye = Make(Fisheye());
  std::vector<std::pair<std::shared_ptr<CameraModel>, double>> cases;  // model, angle from the axis (deg)
  for (double deg : {95.0, 110.0, 118.0}) cases.emplace_back(mei, deg);
  for (double deg : {95.0, 130.0, 170.0, 179.9}) cases.emplace_back(fisheye, deg);
  for (const auto& [model, deg] : cases) {
    const double t = deg * M_PI / 180.0;
    const Eigen::Vector3d p = 2.0 * Eigen::Vector3d(0.6 * std::sin(t), -0.8 * std::sin(t), std::cos(t));
    Eigen::Vector2d uv;
    Mat23 J;
    ASSERT_TRUE(model->Project(p, &uv, &J)) << model->Name() << " " << deg;
    const Mat23 num = NumericJacobian(*model, p, std::min(p.norm(), p.head<2>().norm()));
    const double err = JacobianError(J, num);
    std::printf("[ figures  ] %-12s %6.1f deg relative Jacobian error %.2e\n", model->Name().c_str(), deg, err);
    EXPECT_LT(err, 1e-7) << model->Name() << " " << deg << "\nanalytic\n" << J << "\nnumeric\n" << num;
  }
}

// ---------------------------------------------------------------- lifting

/// Measured: max pixel error of Project(s * Lift(uv)) 4.3e-10 px (ntu), 1.4e-13 (newer college),
/// 5.6e-10 (mei), 3.6e-10 (equidistant) -- the 1e-12 undistortion tolerance times the focal length;
/// ||bearing| - 1| at most 2.2e-16.
TEST(CameraModel, LiftThenProjectReturnsThePixelAtEveryDepth) {
  for (const Case& c : Cases()) {
    const std::vector<Eigen::Vector2d> pixels = PixelGrid(c);
    ASSERT_GT(pixels.size(), 900u) << c.name;
    double worst = 0.0, worst_norm = 0.0;
    for (const Eigen::Vector2d& uv : pixels) {
      Eigen::Vector3d b;
      ASSERT_TRUE(c.model->Lift(uv, &b)) << c.name << " uv " << uv.transpose();
      worst_norm = std::max(worst_norm, std::abs(b.norm() - 1.0));
      EXPECT_NEAR(b.norm(), 1.0, 1e-14) << c.name;
      for (double depth : {0.05, 1.0, 7.5, 300.0}) {
        Eigen::Vector2d back;
        ASSERT_TRUE(c.model->Project(depth * b, &back)) << c.name << " uv " << uv.transpose();
        worst = std::max(worst, (back - uv).norm());
        EXPECT_LT((back - uv).norm(), 1e-6) << c.name << " uv " << uv.transpose() << " depth " << depth;
      }
    }
    std::printf("[ figures  ] %-26s %zu pixels, max round-trip error %.2e px, max ||b| - 1| %.1e\n",
                c.name.c_str(), pixels.size(), worst, worst_norm);
  }
}

/// Lift(Project(p)) is the direction of p. Measured: max angle 8.4e-13 rad (ntu), 2.0e-16 (newer college),
/// 7.7e-13 (mei), 3.8e-13 (equidistant).
TEST(CameraModel, ProjectThenLiftReturnsTheDirection) {
  std::mt19937 rng(42);
  for (const Case& c : Cases()) {
    double worst = 0.0;
    for (const Eigen::Vector3d& p : TestPoints(c, rng)) {
      Eigen::Vector2d uv;
      Eigen::Vector3d b;
      ASSERT_TRUE(c.model->Project(p, &uv));
      ASSERT_TRUE(c.model->Lift(uv, &b)) << c.name << " uv " << uv.transpose();
      const double angle = std::atan2(b.cross(p).norm(), b.dot(p));
      worst = std::max(worst, angle);
      EXPECT_LT(angle, 1e-9) << c.name << " p " << p.transpose();
    }
    std::printf("[ figures  ] %-26s max Lift(Project(p)) angle %.2e rad\n", c.name.c_str(), worst);
  }
}

TEST(CameraModel, LiftFailsOutsideTheModel) {
  // LVI-SAM MEI: the image corners lie beyond the image of the sphere (r2 > 1 / (xi^2 - 1)).
  const std::shared_ptr<CameraModel> mei = Make(LviSamMei());
  Eigen::Vector3d b;
  EXPECT_FALSE(mei->Lift(Eigen::Vector2d(0, 0), &b));
  EXPECT_FALSE(mei->Lift(Eigen::Vector2d(719, 539), &b));
  // Radtan that folds over at r = sqrt(2/3) (x_d = x (1 - r^2 / 2) peaks at 0.544): beyond the peak no
  // undistortion exists; below it the lifted ray lies inside the fold.
  const PinholeRadtan folding(640, 480, 400, 400, 320, 240, Radtan{-0.5, 0.0, 0.0, 0.0});
  EXPECT_FALSE(folding.Lift(Eigen::Vector2d(320 + 400 * 0.6, 240), &b));
  ASSERT_TRUE(folding.Lift(Eigen::Vector2d(320 + 400 * 0.5, 240), &b));
  EXPECT_LT(b.x() / b.z(), std::sqrt(2.0 / 3.0));
  // Radtan x_d = x (1 + 0.4 r^2 - 0.3 r^4) folds over at r = 1.1442 (x_d = 1.1553). From x_d = 1.15 Newton
  // converges to the root beyond the fold (r = 1.1835, d x_d / d x < 0); that ray is never returned.
  const PinholeRadtan pincushion(640, 480, 100, 100, 320, 240, Radtan{0.4, -0.3, 0.0, 0.0});
  const double fold = std::sqrt((1.2 + std::sqrt(1.2 * 1.2 + 6.0)) / 3.0);
  for (double x_d : {1.0, 1.1, 1.15}) {
    const bool lifted = pincushion.Lift(Eigen::Vector2d(320 + 100 * x_d, 240), &b);
    if (x_d < 1.12) {
      EXPECT_TRUE(lifted) << x_d;
    }
    if (lifted) {
      EXPECT_LT(b.x() / b.z(), fold) << x_d;
    }
  }
  // Equidistant with theta_d = theta - theta^3 / 2: not invertible beyond theta = sqrt(2/3).
  const Equidistant fold_fisheye(640, 480, 300, 300, 320, 240, -0.5, 0.0, 0.0, 0.0);
  EXPECT_NEAR(fold_fisheye.MaxTheta(), std::sqrt(2.0 / 3.0), 1e-12);
  const double max_theta_d = std::sqrt(2.0 / 3.0) * (1.0 - 1.0 / 3.0);
  EXPECT_FALSE(fold_fisheye.Lift(Eigen::Vector2d(320 + 300 * (max_theta_d + 1e-3), 240), &b));
  ASSERT_TRUE(fold_fisheye.Lift(Eigen::Vector2d(320 + 300 * (max_theta_d - 1e-3), 240), &b));
  EXPECT_LT(std::acos(b.z()), std::sqrt(2.0 / 3.0));
  // Non-finite pixels.
  for (const Case& c : Cases()) EXPECT_FALSE(c.model->Lift(Eigen::Vector2d(NAN, 10.0), &b)) << c.name;
}

// ---------------------------------------------------------------- points that cannot be projected

TEST(CameraModel, PinholeRejectsPointsBehindTheCamera) {
  for (const CameraParams& params : {NtuViral(), NewerCollege()}) {
    const std::shared_ptr<CameraModel> m = Make(params);
    Eigen::Vector2d uv;
    EXPECT_FALSE(m->Project(Eigen::Vector3d(0.1, 0.2, -1.0), &uv)) << params.model;
    EXPECT_FALSE(m->Project(Eigen::Vector3d(0.0, 0.0, -3.0), &uv)) << params.model;
    EXPECT_FALSE(m->Project(Eigen::Vector3d(1.0, -2.0, 0.0), &uv)) << params.model;
    EXPECT_FALSE(m->Project(Eigen::Vector3d(1.0, 0.0, 1e-10), &uv)) << params.model;  // Z <= 1e-9 |p|
    EXPECT_FALSE(m->Project(Eigen::Vector3d::Zero(), &uv)) << params.model;
    EXPECT_TRUE(m->Project(Eigen::Vector3d(1.0, 0.0, 1e-8), &uv)) << params.model;
    EXPECT_TRUE(m->Project(Eigen::Vector3d(0.0, 0.0, 1e-30), &uv)) << params.model;
  }
}

TEST(CameraModel, MeiRejectsDirectionsOutsideTheUnifiedModel) {
  Eigen::Vector2d uv;
  const auto at_angle = [](double cos_t) {
    return Eigen::Vector3d(std::sqrt(1.0 - cos_t * cos_t), 0.0, cos_t);
  };
  // xi < 1: Z + xi |p| <= 0 for cos(theta) <= -xi, the antipode included.
  const Mei narrow(640, 480, 0.8, Radtan{-0.1, 0.05, 0.0, 0.0}, 300, 300, 320, 240);
  EXPECT_FALSE(narrow.Project(Eigen::Vector3d(0, 0, -1), &uv));
  EXPECT_FALSE(narrow.Project(at_angle(-0.9), &uv));
  EXPECT_FALSE(narrow.Project(at_angle(-0.8), &uv));
  EXPECT_TRUE(narrow.Project(at_angle(-0.7), &uv));
  // xi = 1: the antipode alone.
  const Mei sphere(640, 480, 1.0, Radtan(), 300, 300, 320, 240);
  EXPECT_FALSE(sphere.Project(Eigen::Vector3d(0, 0, -2), &uv));
  EXPECT_TRUE(sphere.Project(at_angle(-0.999), &uv));
  // xi > 1 (LVI-SAM): Z + xi |p| > 0 everywhere, but beyond cos(theta) = -1/xi the projection folds
  // back (the antipode would land on (u0, v0)); those points are rejected too.
  const std::shared_ptr<CameraModel> lvi = Make(LviSamMei());
  const double xi = LviSamMei().intrinsics[0];
  EXPECT_FALSE(lvi->Project(Eigen::Vector3d(0, 0, -1), &uv));
  EXPECT_FALSE(lvi->Project(at_angle(-1.0 / xi - 1e-6), &uv));
  EXPECT_TRUE(lvi->Project(at_angle(-1.0 / xi + 1e-6), &uv));
  EXPECT_FALSE(lvi->Project(Eigen::Vector3d::Zero(), &uv));
}

TEST(CameraModel, EquidistantRejectsTheOriginAndAnglesBeyondTheModel) {
  Eigen::Vector2d uv;
  const std::shared_ptr<CameraModel> fisheye = Make(Fisheye());
  EXPECT_DOUBLE_EQ(static_cast<const Equidistant&>(*fisheye).MaxTheta(), M_PI);  // monotonic up to pi
  EXPECT_FALSE(fisheye->Project(Eigen::Vector3d::Zero(), &uv));
  EXPECT_FALSE(fisheye->Project(Eigen::Vector3d(0, 0, -1), &uv));  // theta = pi, no direction
  EXPECT_TRUE(fisheye->Project(Eigen::Vector3d(1e-3, 0, -1), &uv));
  const Equidistant fold_fisheye(640, 480, 300, 300, 320, 240, -0.5, 0.0, 0.0, 0.0);
  const double t = std::sqrt(2.0 / 3.0);
  EXPECT_TRUE(fold_fisheye.Project(Eigen::Vector3d(std::sin(t - 1e-6), 0, std::cos(t - 1e-6)), &uv));
  EXPECT_FALSE(fold_fisheye.Project(Eigen::Vector3d(std::sin(t + 1e-6), 0, std::cos(t + 1e-6)), &uv));
}

// ---------------------------------------------------------------- exact values

TEST(CameraModel, PinholeWithoutDistortionIsExact) {
  const CameraParams params = NewerCollege();
  const double fx = params.intrinsics[0], fy = params.intrinsics[1];
  const double cx = params.intrinsics[2], cy = params.intrinsics[3];
  const std::shared_ptr<CameraModel> m = Make(params);
  Eigen::Vector2d uv;
  ASSERT_TRUE(m->Project(Eigen::Vector3d(1, 2, 4), &uv));
  EXPECT_EQ(uv.x(), fx / 4 + cx);
  EXPECT_EQ(uv.y(), 2 * fy / 4 + cy);
  Eigen::Vector3d b;
  ASSERT_TRUE(m->Lift(Eigen::Vector2d(cx, cy), &b));
  EXPECT_EQ(b, Eigen::Vector3d::UnitZ());
}

/// Expected values evaluated by hand (40-digit decimal arithmetic) from the equations in the header.
TEST(CameraModel, KnownValues) {
  Eigen::Vector2d uv;
  // NTU VIRAL radtan, p = (0.2, -0.1, 1): r2 = 0.05, radial = 1 + k1 r2 + k2 r2^2 = 0.98521298914817373,
  // x_d = 0.2 radial + 2 p1 (-0.02) + p2 (0.13) = 0.19705295223062330, y_d = -0.098522563603068991.
  ASSERT_TRUE(Make(NtuViral())->Project(Eigen::Vector3d(0.2, -0.1, 1.0), &uv));
  EXPECT_NEAR(uv.x(), 439.89174496145630900, 1e-10);
  EXPECT_NEAR(uv.y(), 189.91497672821438048, 1e-10);
  // LVI-SAM MEI: p = (0.6, 0.8, 0) (90 deg off-axis): x = 0.6 / xi, y = 0.8 / xi; p = (0.1, -0.3, 1).
  const std::shared_ptr<CameraModel> mei = Make(LviSamMei());
  ASSERT_TRUE(mei->Project(Eigen::Vector3d(0.6, 0.8, 0.0), &uv));
  EXPECT_NEAR(uv.x(), 579.25976869994058152, 1e-10);
  EXPECT_NEAR(uv.y(), 548.04393008086035822, 1e-10);
  ASSERT_TRUE(mei->Project(Eigen::Vector3d(0.1, -0.3, 1.0), &uv));
  EXPECT_NEAR(uv.x(), 399.60673415472778333, 1e-10);
  EXPECT_NEAR(uv.y(), 214.70378428160835660, 1e-10);
  // Equidistant: p = (1, 0, 1) has theta = pi / 4; p = (0.3, -0.4, -0.5) has theta = 3 pi / 4.
  const std::shared_ptr<CameraModel> fisheye = Make(Fisheye());
  ASSERT_TRUE(fisheye->Project(Eigen::Vector3d(1.0, 0.0, 1.0), &uv));
  EXPECT_NEAR(uv.x(), 617.42478755231268704, 1e-10);
  EXPECT_NEAR(uv.y(), 240.0, 1e-12);
  ASSERT_TRUE(fisheye->Project(Eigen::Vector3d(0.3, -0.4, -0.5), &uv));
  EXPECT_NEAR(uv.x(), 1644.7396911183045447, 1e-9);
  EXPECT_NEAR(uv.y(), -1526.3195881577393930, 1e-9);
  // Every model maps the optical axis to its principal point.
  for (const Case& c : Cases()) {
    const std::vector<double> k = c.model->Intrinsics();
    const Eigen::Vector2d pp = c.model->Name() == "mei" ? Eigen::Vector2d(k[7], k[8]) : Eigen::Vector2d(k[2], k[3]);
    ASSERT_TRUE(c.model->Project(Eigen::Vector3d(0, 0, 3), &uv));
    EXPECT_EQ(uv, pp) << c.name;
  }
}

// ---------------------------------------------------------------- image bounds

TEST(CameraModel, InImageUsesPixelCentresAndTheBorder) {
  const std::shared_ptr<CameraModel> m = Make(NtuViral());
  EXPECT_EQ(m->Width(), 752);
  EXPECT_EQ(m->Height(), 480);
  EXPECT_TRUE(m->InImage({0.0, 0.0}));
  EXPECT_TRUE(m->InImage({751.0, 479.0}));
  EXPECT_FALSE(m->InImage({751.01, 100.0}));
  EXPECT_FALSE(m->InImage({100.0, -0.01}));
  EXPECT_FALSE(m->InImage({4.9, 100.0}, 5.0));
  EXPECT_TRUE(m->InImage({5.0, 474.0}, 5.0));
  EXPECT_FALSE(m->InImage({5.0, 474.1}, 5.0));
  EXPECT_FALSE(m->InImage({NAN, 10.0}));
}

// ---------------------------------------------------------------- factory

std::string MakeError(const CameraParams& params) {
  std::string error;
  EXPECT_EQ(MakeCameraModel(params, &error), nullptr) << params.model;
  return error;
}

TEST(MakeCameraModel, RejectsBadParamsWithAMessageThatNamesTheProblem) {
  CameraParams p = NtuViral();
  p.model = "pinhole-equi";
  EXPECT_THAT(MakeError(p), HasSubstr("unknown camera model 'pinhole-equi'"));
  EXPECT_THAT(MakeError(p), HasSubstr("equidistant"));  // lists the known models

  p = LviSamMei();
  p.intrinsics.pop_back();
  EXPECT_THAT(MakeError(p), HasSubstr("'mei' expects 9 intrinsics [xi k1 k2 p1 p2 gamma1 gamma2 u0 v0], got 8"));
  p = NewerCollege();
  p.intrinsics = NtuViral().intrinsics;
  EXPECT_THAT(MakeError(p), HasSubstr("'pinhole' expects 4 intrinsics [fx fy cx cy], got 8"));
  p = Fisheye();
  p.intrinsics.clear();
  EXPECT_THAT(MakeError(p), HasSubstr("'equidistant' expects 8 intrinsics"));
  EXPECT_THAT(MakeError(p), HasSubstr("got 0"));

  p = NtuViral();
  p.width = 0;
  EXPECT_THAT(MakeError(p), HasSubstr("'pinhole-radtan': width and height must be positive, got 0 x 480"));
  p = Fisheye();
  p.height = -5;
  EXPECT_THAT(MakeError(p), HasSubstr("got 640 x -5"));

  p = NtuViral();
  p.intrinsics[1] = 0.0;
  EXPECT_THAT(MakeError(p), HasSubstr("focal lengths"));
  p = LviSamMei();
  p.intrinsics[5] = -669.0;  // gamma1
  EXPECT_THAT(MakeError(p), HasSubstr("'mei': focal lengths (intrinsics 5 and 6"));
  p = Fisheye();
  p.intrinsics[4] = NAN;
  EXPECT_THAT(MakeError(p), HasSubstr("intrinsic 4 of [fx fy cx cy k1 k2 k3 k4] is not finite"));

  p.model = "nope";
  EXPECT_EQ(MakeCameraModel(p, nullptr), nullptr);  // a null error pointer is allowed
}

TEST(MakeCameraModel, BuildsEachModelAndRoundTripsItsParams) {
  for (const CameraParams& p : {NtuViral(), NewerCollege(), LviSamMei(), Fisheye()}) {
    const std::shared_ptr<CameraModel> m = Make(p);
    ASSERT_NE(m, nullptr);
    EXPECT_EQ(m->Name(), p.model);
    EXPECT_EQ(m->Width(), p.width);
    EXPECT_EQ(m->Height(), p.height);
    EXPECT_EQ(m->Intrinsics(), p.intrinsics);
  }
  EXPECT_NE(dynamic_cast<const PinholeRadtan*>(Make(NtuViral()).get()), nullptr);
  EXPECT_NE(dynamic_cast<const PinholeRadtan*>(Make(NewerCollege()).get()), nullptr);
  EXPECT_NE(dynamic_cast<const Mei*>(Make(LviSamMei()).get()), nullptr);
  EXPECT_NE(dynamic_cast<const Equidistant*>(Make(Fisheye()).get()), nullptr);
}

// ---------------------------------------------------------------- OpenCV cross-checks (optional)

#ifdef CLIC_TEST_WITH_OPENCV
cv::Mat ToCv(const std::vector<Eigen::Vector3d>& points) {
  cv::Mat m(static_cast<int>(points.size()), 1, CV_64FC3);
  for (std::size_t i = 0; i < points.size(); ++i) {
    m.at<cv::Vec3d>(static_cast<int>(i)) = cv::Vec3d(points[i].x(), points[i].y(), points[i].z());
  }
  return m;
}

/// OpenCV's pixels and d uv / d t (= d uv / d p at R = I, t = 0) against ours.
void ExpectMatchesOpenCv(const Case& c, const std::vector<Eigen::Vector3d>& points, const cv::Mat& image_points,
                         const cv::Mat& jacobian, int t_column) {
  double worst_uv = 0.0, worst_j = 0.0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    Eigen::Vector2d uv;
    Mat23 J;
    ASSERT_TRUE(c.model->Project(points[i], &uv, &J));
    const cv::Vec2d cv_uv = image_points.at<cv::Vec2d>(static_cast<int>(i));
    Mat23 cv_J;
    for (int r = 0; r < 2; ++r) {
      for (int k = 0; k < 3; ++k) cv_J(r, k) = jacobian.at<double>(2 * static_cast<int>(i) + r, t_column + k);
    }
    worst_uv = std::max(worst_uv, (uv - Eigen::Vector2d(cv_uv[0], cv_uv[1])).norm());
    worst_j = std::max(worst_j, JacobianError(J, cv_J));
  }
  std::printf("[ figures  ] %-26s vs OpenCV: max pixel difference %.2e px, Jacobian %.2e\n", c.name.c_str(),
              worst_uv, worst_j);
  EXPECT_LT(worst_uv, 1e-9) << c.name;
  EXPECT_LT(worst_j, 1e-9) << c.name;
}

TEST(CameraModel, AgreesWithOpenCv) {
  std::mt19937 rng(43);
  const cv::Mat zero = cv::Mat::zeros(3, 1, CV_64F);
  for (const Case& c : Cases()) {
    std::vector<Eigen::Vector3d> points = TestPoints(c, rng);
    points.erase(std::remove_if(points.begin(), points.end(),
                                [](const Eigen::Vector3d& p) { return p.head<2>().norm() < 1e-6 * p.z(); }),
                 points.end());  // OpenCV's fisheye divides by r
    const std::vector<double> k = c.model->Intrinsics();
    cv::Mat image_points, jacobian;
    if (c.model->Name() == "mei") {
      const cv::Matx33d K(k[5], 0, k[7], 0, k[6], k[8], 0, 0, 1);
      cv::omnidir::projectPoints(ToCv(points), image_points, zero, zero, K, k[0],
                                 cv::Vec4d(k[1], k[2], k[3], k[4]), jacobian);
      ExpectMatchesOpenCv(c, points, image_points, jacobian, 3);  // columns: om, T, f, c, s, D, xi
    } else if (c.model->Name() == "equidistant") {
      const cv::Matx33d K(k[0], 0, k[2], 0, k[1], k[3], 0, 0, 1);
      cv::fisheye::projectPoints(ToCv(points), image_points, zero, zero, K, cv::Vec4d(k[4], k[5], k[6], k[7]), 0.0,
                                 jacobian);
      ExpectMatchesOpenCv(c, points, image_points, jacobian, 11);  // columns: f, c, k, om, T, alpha
    } else {
      const cv::Matx33d K(k[0], 0, k[2], 0, k[1], k[3], 0, 0, 1);
      std::vector<double> dist(4, 0.0);
      for (std::size_t j = 4; j < k.size(); ++j) dist[j - 4] = k[j];
      cv::projectPoints(ToCv(points), zero, zero, K, dist, image_points, jacobian);
      ExpectMatchesOpenCv(c, points, image_points, jacobian, 3);  // columns: r, t, f, c, dist
    }
  }
}
#endif  // CLIC_TEST_WITH_OPENCV

}  // namespace
}  // namespace clic::visual
