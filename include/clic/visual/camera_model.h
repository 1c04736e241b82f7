#pragma once
/// Camera models: projection of points in camera coordinates to pixels (with the analytic Jacobian
/// d uv / d p_c) and lifting of pixels to unit bearing vectors. Eigen and the standard library only.
///
/// Conventions (every model):
///   p_c = [X Y Z] in camera coordinates, z along the optical axis.
///   uv = [u v] in pixels, pixel centres at integer coordinates, (0, 0) the centre of the top-left pixel.
///   Lift returns a direction: Project(s * Lift(uv)) = uv for every depth s > 0.
#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

namespace clic::visual {

/// Parameters as written in a config file.
struct CameraParams {
  /// "pinhole-radtan", "pinhole" (no distortion), "mei" or "equidistant".
  std::string model;
  /// Image size in pixels.
  int width = 0, height = 0;
  /// pinhole-radtan: [fx fy cx cy k1 k2 p1 p2]; pinhole: [fx fy cx cy];
  /// mei: [xi k1 k2 p1 p2 gamma1 gamma2 u0 v0]; equidistant: [fx fy cx cy k1 k2 k3 k4].
  std::vector<double> intrinsics;
};

class CameraModel {
 public:
  virtual ~CameraModel() = default;
  int Width() const { return width_; }
  int Height() const { return height_; }
  /// The model name as in CameraParams::model.
  virtual std::string Name() const = 0;
  /// The intrinsics in the config order of Name(): MakeCameraModel({Name(), w, h, Intrinsics()})
  /// rebuilds this model.
  virtual std::vector<double> Intrinsics() const = 0;
  /// Projects a point in camera coordinates to pixel coordinates. Returns false when the point
  /// cannot be projected by the model (see each model). J (optional) = d uv / d p_c (2x3), analytic.
  /// Does NOT check image bounds.
  virtual bool Project(const Eigen::Vector3d& p_c, Eigen::Vector2d* uv,
                       Eigen::Matrix<double, 2, 3>* J = nullptr) const = 0;
  /// Lifts a pixel to the unit bearing vector (norm 1) of the ray through it, in camera coordinates.
  /// Returns false if the pixel cannot be lifted (e.g. undistortion does not converge).
  virtual bool Lift(const Eigen::Vector2d& uv, Eigen::Vector3d* bearing) const = 0;
  /// True if border <= u <= width - 1 - border and border <= v <= height - 1 - border (pixels).
  bool InImage(const Eigen::Vector2d& uv, double border = 0.0) const;

 protected:
  CameraModel(int width, int height);

 private:
  int width_, height_;
};

/// Radial-tangential distortion coefficients (OpenCV / Kalibr "radtan" with two radial terms).
struct Radtan {
  double k1 = 0.0, k2 = 0.0, p1 = 0.0, p2 = 0.0;
  bool IsZero() const { return k1 == 0.0 && k2 == 0.0 && p1 == 0.0 && p2 == 0.0; }
};

/// Pinhole with radial-tangential distortion ("pinhole-radtan"; "pinhole" when all coefficients are 0):
///   x = X / Z,  y = Y / Z,  r2 = x^2 + y^2,  radial = 1 + k1 r2 + k2 r2^2,
///   x_d = x radial + 2 p1 x y + p2 (r2 + 2 x^2),   y_d = y radial + p1 (r2 + 2 y^2) + 2 p2 x y,
///   u = fx x_d + cx,  v = fy y_d + cy.
/// Project fails for points behind the camera: Z <= 1e-9 |p|.
/// Lift inverts the distortion by Newton's method (fails if it does not converge or lands where the
/// distortion folds over, det(d x_d / d x) <= 0), then returns [x y 1] / |[x y 1]|.
class PinholeRadtan final : public CameraModel {
 public:
  PinholeRadtan(int width, int height, double fx, double fy, double cx, double cy,
                const Radtan& distortion = Radtan());
  /// "pinhole" if the distortion is zero, else "pinhole-radtan".
  std::string Name() const override;
  /// [fx fy cx cy] for "pinhole", [fx fy cx cy k1 k2 p1 p2] for "pinhole-radtan".
  std::vector<double> Intrinsics() const override;
  bool Project(const Eigen::Vector3d& p_c, Eigen::Vector2d* uv,
               Eigen::Matrix<double, 2, 3>* J = nullptr) const override;
  bool Lift(const Eigen::Vector2d& uv, Eigen::Vector3d* bearing) const override;

 private:
  double fx_, fy_, cx_, cy_;
  Radtan d_;
};

/// Unified omnidirectional model of Mei and Rives ("mei"; camodocs / VINS-Mono CataCamera,
/// cv::omnidir), intrinsics [xi k1 k2 p1 p2 gamma1 gamma2 u0 v0]:
///   p_s = p / |p|,  x = p_s.x / (p_s.z + xi),  y = p_s.y / (p_s.z + xi),
///   (x_d, y_d) = radtan(k1 k2 p1 p2) of (x, y) as in PinholeRadtan,  u = gamma1 x_d + u0,  v = gamma2 y_d + v0.
/// Project fails for |p| = 0, for Z + xi |p| <= 1e-9 |p|, and (only possible when xi > 1) for
/// |p| + xi Z <= 1e-9 |p|:
/// beyond that angle (cos(theta) < -1/xi) the projection folds back and a point would land on the same
/// pixel as one nearer the axis (the antipode of the axis would land on (u0, v0)).
/// Lift: undistort (x, y), r2 = x^2 + y^2; fails if 1 + (1 - xi^2) r2 < 0 (outside the image of the
/// sphere); else bearing = ((xi + sqrt(1 + (1 - xi^2) r2)) / (1 + r2)) [x y 1] - [0 0 xi], normalized.
class Mei final : public CameraModel {
 public:
  Mei(int width, int height, double xi, const Radtan& distortion, double gamma1, double gamma2,
      double u0, double v0);
  std::string Name() const override { return "mei"; }
  std::vector<double> Intrinsics() const override;
  bool Project(const Eigen::Vector3d& p_c, Eigen::Vector2d* uv,
               Eigen::Matrix<double, 2, 3>* J = nullptr) const override;
  bool Lift(const Eigen::Vector2d& uv, Eigen::Vector3d* bearing) const override;

 private:
  double xi_;
  Radtan d_;
  double gamma1_, gamma2_, u0_, v0_;
};

/// Equidistant / Kannala-Brandt model ("equidistant", as OpenCV fisheye), intrinsics
/// [fx fy cx cy k1 k2 k3 k4]:
///   r = sqrt(X^2 + Y^2),  theta = atan2(r, Z),
///   theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8),
///   x_d = theta_d X / r,  y_d = theta_d Y / r  (-> X / Z, Y / Z as r -> 0),  u = fx x_d + cx,  v = fy y_d + cy.
/// MaxTheta() is the first angle in (0, pi] where d theta_d / d theta <= 0 (pi if none): beyond it the
/// polynomial is not invertible. Project fails for |p| = 0 and theta >= MaxTheta().
/// Lift solves theta_d(theta) = |(x_d, y_d)| on [0, MaxTheta()) by safeguarded Newton; fails if
/// |(x_d, y_d)| >= theta_d(MaxTheta()).
class Equidistant final : public CameraModel {
 public:
  Equidistant(int width, int height, double fx, double fy, double cx, double cy, double k1, double k2,
              double k3, double k4);
  std::string Name() const override { return "equidistant"; }
  std::vector<double> Intrinsics() const override;
  bool Project(const Eigen::Vector3d& p_c, Eigen::Vector2d* uv,
               Eigen::Matrix<double, 2, 3>* J = nullptr) const override;
  bool Lift(const Eigen::Vector2d& uv, Eigen::Vector3d* bearing) const override;
  /// Largest angle from the optical axis (rad) that the model projects.
  double MaxTheta() const { return max_theta_; }

 private:
  double fx_, fy_, cx_, cy_;
  Eigen::Vector4d k_;
  double max_theta_;    // first root of d theta_d / d theta in (0, pi], or pi
  double max_theta_d_;  // theta_d(max_theta_)
};

/// Builds a model; returns nullptr and sets *error (if error is not null) to a clear message (which
/// model, which count of intrinsics was expected and received) on a bad model name, a wrong number of
/// intrinsics, non-finite intrinsics, or non-positive width/height/focal lengths.
std::unique_ptr<CameraModel> MakeCameraModel(const CameraParams& params, std::string* error);

}  // namespace clic::visual
