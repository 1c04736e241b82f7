#include "clic/visual/camera_model.h"

#include <cmath>
#include <sstream>

#include "clic/common/assert.h"

namespace clic::visual {
namespace {

using Mat23 = Eigen::Matrix<double, 2, 3>;

/// Points with Z (pinhole) or Z + xi |p| (MEI) below this fraction of |p| are behind the camera.
constexpr double kMinDepthRatio = 1e-9;
/// Undistortion: Newton iterations and the residual (normalized coordinates) that counts as converged.
constexpr int kMaxUndistortIterations = 20;
constexpr double kUndistortTolerance = 1e-12;
/// Equidistant lifting: safeguarded Newton iterations (bisection alone would need ~45 on [0, pi]).
constexpr int kMaxThetaIterations = 60;
constexpr double kThetaTolerance = 1e-12;
/// Equidistant: below r / Z = kSeriesRatio, atan(r / Z) / r is replaced by its series (1 - u^2 / 3) / Z.
constexpr double kSeriesRatio = 1e-4;

/// Radtan distortion of normalized coordinates (see PinholeRadtan); J (optional) = d xy_d / d xy.
///   d x_d / d x = radial + 2 x^2 (k1 + 2 k2 r2) + 2 p1 y + 6 p2 x,
///   d y_d / d y = radial + 2 y^2 (k1 + 2 k2 r2) + 6 p1 y + 2 p2 x,
///   d x_d / d y = d y_d / d x = 2 x y (k1 + 2 k2 r2) + 2 p1 x + 2 p2 y.
Eigen::Vector2d Distort(const Radtan& d, const Eigen::Vector2d& xy, Eigen::Matrix2d* J) {
  const double x = xy.x(), y = xy.y();
  const double x2 = x * x, y2 = y * y, xy2 = 2.0 * x * y, r2 = x2 + y2;
  const double radial = 1.0 + r2 * (d.k1 + r2 * d.k2);
  const Eigen::Vector2d xy_d(x * radial + d.p1 * xy2 + d.p2 * (r2 + 2.0 * x2),
                             y * radial + d.p1 * (r2 + 2.0 * y2) + d.p2 * xy2);
  if (J != nullptr) {
    const double dradial_dr2 = d.k1 + 2.0 * d.k2 * r2;
    const double off = xy2 * dradial_dr2 + 2.0 * d.p1 * x + 2.0 * d.p2 * y;
    *J << radial + 2.0 * x2 * dradial_dr2 + 2.0 * d.p1 * y + 6.0 * d.p2 * x, off,  //
        off, radial + 2.0 * y2 * dradial_dr2 + 6.0 * d.p1 * y + 2.0 * d.p2 * x;
  }
  return xy_d;
}

/// Inverts Distort by Newton's method from xy = xy_d. Fails if the residual does not drop below
/// kUndistortTolerance within kMaxUndistortIterations, or if the solution lies where the distortion
/// folds over (det(d xy_d / d xy) <= 0: another, nearer-the-axis point has the same image).
bool Undistort(const Radtan& d, const Eigen::Vector2d& xy_d, Eigen::Vector2d* xy) {
  if (d.IsZero()) {
    *xy = xy_d;
    return xy_d.allFinite();
  }
  Eigen::Vector2d x = xy_d;
  for (int it = 0; it <= kMaxUndistortIterations; ++it) {
    Eigen::Matrix2d J;
    const Eigen::Vector2d e = Distort(d, x, &J) - xy_d;
    if (!e.allFinite()) return false;
    if (e.norm() < kUndistortTolerance) {
      *xy = x;
      return J(0, 0) * J(1, 1) - J(0, 1) * J(1, 0) > 0.0;
    }
    if (it == kMaxUndistortIterations) break;
    const double det = J(0, 0) * J(1, 1) - J(0, 1) * J(1, 0);
    if (!(std::abs(det) > 1e-15)) return false;
    // 2x2 inverse: [a b; c d]^-1 = [d -b; -c a] / det.
    x -= Eigen::Vector2d(J(1, 1) * e.x() - J(0, 1) * e.y(), -J(1, 0) * e.x() + J(0, 0) * e.y()) / det;
  }
  return false;
}

/// P(theta) = theta_d / theta = 1 + k1 t^2 + k2 t^4 + k3 t^6 + k4 t^8.
double Poly(const Eigen::Vector4d& k, double theta) {
  const double t2 = theta * theta;
  return 1.0 + t2 * (k[0] + t2 * (k[1] + t2 * (k[2] + t2 * k[3])));
}

/// Equidistant polynomial theta_d(theta) = theta P(theta).
double ThetaD(const Eigen::Vector4d& k, double theta) { return theta * Poly(k, theta); }

/// d theta_d / d theta = 1 + 3 k1 t^2 + 5 k2 t^4 + 7 k3 t^6 + 9 k4 t^8.
double ThetaDDerivative(const Eigen::Vector4d& k, double theta) {
  const double t2 = theta * theta;
  return 1.0 + t2 * (3.0 * k[0] + t2 * (5.0 * k[1] + t2 * (7.0 * k[2] + t2 * 9.0 * k[3])));
}

/// First theta in (0, pi] with d theta_d / d theta <= 0 (sampled every pi / 2000, then bisected), else pi.
double FirstFold(const Eigen::Vector4d& k) {
  constexpr int kSamples = 2000;
  double lo = 0.0;
  for (int i = 1; i <= kSamples; ++i) {
    const double hi = M_PI * i / kSamples;
    if (ThetaDDerivative(k, hi) > 0.0) {
      lo = hi;
      continue;
    }
    double a = lo, b = hi;  // derivative > 0 at a, <= 0 at b
    for (int j = 0; j < 60; ++j) {
      const double m = 0.5 * (a + b);
      (ThetaDDerivative(k, m) > 0.0 ? a : b) = m;
    }
    return a;
  }
  return M_PI;
}

/// Solves theta_d(theta) = theta_d_target on [0, max_theta] (where theta_d increases) by Newton's
/// method, falling back to bisection whenever a step leaves the bracket.
bool SolveTheta(const Eigen::Vector4d& k, double theta_d_target, double max_theta, double* theta) {
  double lo = 0.0, hi = max_theta;
  double t = std::min(theta_d_target, 0.5 * max_theta);
  for (int it = 0; it < kMaxThetaIterations; ++it) {
    const double f = ThetaD(k, t) - theta_d_target;
    if (std::abs(f) < kThetaTolerance) {
      *theta = t;
      return true;
    }
    (f > 0.0 ? hi : lo) = t;
    const double next = t - f / ThetaDDerivative(k, t);
    t = (next > lo && next < hi) ? next : 0.5 * (lo + hi);
  }
  return false;
}

/// Number formatting for error messages.
template <typename T>
std::string Str(const T& v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

struct ModelSpec {
  const char* name;
  std::size_t count;
  const char* layout;
  int focal[2];  // indices of the two focal lengths
};

constexpr ModelSpec kSpecs[] = {
    {"pinhole-radtan", 8, "[fx fy cx cy k1 k2 p1 p2]", {0, 1}},
    {"pinhole", 4, "[fx fy cx cy]", {0, 1}},
    {"mei", 9, "[xi k1 k2 p1 p2 gamma1 gamma2 u0 v0]", {5, 6}},
    {"equidistant", 8, "[fx fy cx cy k1 k2 k3 k4]", {0, 1}},
};

/// The spec of a model name, or nullptr.
const ModelSpec* FindSpec(const std::string& name) {
  for (const ModelSpec& s : kSpecs) {
    if (name == s.name) return &s;
  }
  return nullptr;
}

/// Empty if params fit the spec, else what is wrong.
std::string Validate(const ModelSpec& spec, const CameraParams& params) {
  const std::string model = std::string("camera model '") + spec.name + "'";
  if (params.width <= 0 || params.height <= 0) {
    return model + ": width and height must be positive, got " + Str(params.width) + " x " +
           Str(params.height);
  }
  const std::vector<double>& v = params.intrinsics;
  if (v.size() != spec.count) {
    return model + " expects " + Str(spec.count) + " intrinsics " + spec.layout + ", got " + Str(v.size());
  }
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i])) return model + ": intrinsic " + Str(i) + " of " + spec.layout + " is not finite";
  }
  const double f0 = v[spec.focal[0]], f1 = v[spec.focal[1]];
  if (!(f0 > 0.0) || !(f1 > 0.0)) {
    return model + ": focal lengths (intrinsics " + Str(spec.focal[0]) + " and " + Str(spec.focal[1]) + " of " +
           spec.layout + ") must be positive, got " + Str(f0) + " and " + Str(f1);
  }
  return {};
}

}  // namespace

// ---------------------------------------------------------------- CameraModel

CameraModel::CameraModel(int width, int height) : width_(width), height_(height) {
  CLIC_ASSERT(width > 0 && height > 0, "camera image size must be positive");
}

bool CameraModel::InImage(const Eigen::Vector2d& uv, double border) const {
  return uv.x() >= border && uv.x() <= width_ - 1.0 - border && uv.y() >= border &&
         uv.y() <= height_ - 1.0 - border;
}

// ---------------------------------------------------------------- PinholeRadtan

PinholeRadtan::PinholeRadtan(int width, int height, double fx, double fy, double cx, double cy,
                             const Radtan& distortion)
    : CameraModel(width, height), fx_(fx), fy_(fy), cx_(cx), cy_(cy), d_(distortion) {
  CLIC_ASSERT(fx > 0.0 && fy > 0.0, "pinhole focal lengths must be positive");
}

std::string PinholeRadtan::Name() const { return d_.IsZero() ? "pinhole" : "pinhole-radtan"; }

std::vector<double> PinholeRadtan::Intrinsics() const {
  if (d_.IsZero()) return {fx_, fy_, cx_, cy_};
  return {fx_, fy_, cx_, cy_, d_.k1, d_.k2, d_.p1, d_.p2};
}

/// J = diag(fx, fy) * d xy_d / d xy * [1/Z 0 -x/Z; 0 1/Z -y/Z].
bool PinholeRadtan::Project(const Eigen::Vector3d& p_c, Eigen::Vector2d* uv, Mat23* J) const {
  const double z = p_c.z();
  if (!(z > kMinDepthRatio * p_c.norm())) return false;
  const Eigen::Vector2d xy(p_c.x() / z, p_c.y() / z);
  Eigen::Matrix2d J_d;
  const Eigen::Vector2d xy_d = Distort(d_, xy, J != nullptr ? &J_d : nullptr);
  *uv = Eigen::Vector2d(fx_ * xy_d.x() + cx_, fy_ * xy_d.y() + cy_);
  if (J != nullptr) {
    const double inv_z = 1.0 / z;
    Mat23 J_xy;
    J_xy << inv_z, 0.0, -xy.x() * inv_z,  //
        0.0, inv_z, -xy.y() * inv_z;
    *J = Eigen::Vector2d(fx_, fy_).asDiagonal() * (J_d * J_xy);
  }
  return true;
}

bool PinholeRadtan::Lift(const Eigen::Vector2d& uv, Eigen::Vector3d* bearing) const {
  Eigen::Vector2d xy;
  if (!Undistort(d_, Eigen::Vector2d((uv.x() - cx_) / fx_, (uv.y() - cy_) / fy_), &xy)) return false;
  *bearing = Eigen::Vector3d(xy.x(), xy.y(), 1.0).normalized();
  return true;
}

// ---------------------------------------------------------------- Mei

Mei::Mei(int width, int height, double xi, const Radtan& distortion, double gamma1, double gamma2,
         double u0, double v0)
    : CameraModel(width, height), xi_(xi), d_(distortion), gamma1_(gamma1), gamma2_(gamma2), u0_(u0), v0_(v0) {
  CLIC_ASSERT(gamma1 > 0.0 && gamma2 > 0.0, "MEI focal lengths must be positive");
}

std::vector<double> Mei::Intrinsics() const {
  return {xi_, d_.k1, d_.k2, d_.p1, d_.p2, gamma1_, gamma2_, u0_, v0_};
}

/// With D = Z + xi |p|:  x = X / D,  y = Y / D  (the same as p_s.x / (p_s.z + xi)),
///   d xy / d p = ([1 0 0; 0 1 0] - [x; y] (e_z + xi p / |p|)^T) / D,
///   J = diag(gamma1, gamma2) * d xy_d / d xy * d xy / d p.
bool Mei::Project(const Eigen::Vector3d& p_c, Eigen::Vector2d* uv, Mat23* J) const {
  const double rho = p_c.norm();
  if (!(rho > 0.0)) return false;
  const double D = p_c.z() + xi_ * rho;
  const double min_d = kMinDepthRatio * rho;
  if (!(D > min_d) || !(rho + xi_ * p_c.z() > min_d)) return false;
  const Eigen::Vector2d xy(p_c.x() / D, p_c.y() / D);
  Eigen::Matrix2d J_d;
  const Eigen::Vector2d xy_d = Distort(d_, xy, J != nullptr ? &J_d : nullptr);
  *uv = Eigen::Vector2d(gamma1_ * xy_d.x() + u0_, gamma2_ * xy_d.y() + v0_);
  if (J != nullptr) {
    const Eigen::Vector3d dD_dp = Eigen::Vector3d::UnitZ() + (xi_ / rho) * p_c;
    Mat23 J_xy = Mat23::Identity() - xy * dD_dp.transpose();
    J_xy /= D;
    *J = Eigen::Vector2d(gamma1_, gamma2_).asDiagonal() * (J_d * J_xy);
  }
  return true;
}

bool Mei::Lift(const Eigen::Vector2d& uv, Eigen::Vector3d* bearing) const {
  Eigen::Vector2d xy;
  if (!Undistort(d_, Eigen::Vector2d((uv.x() - u0_) / gamma1_, (uv.y() - v0_) / gamma2_), &xy)) return false;
  const double r2 = xy.squaredNorm();
  const double disc = 1.0 + (1.0 - xi_ * xi_) * r2;
  if (!(disc >= 0.0)) return false;  // outside the image of the unit sphere
  const double factor = (xi_ + std::sqrt(disc)) / (1.0 + r2);
  const Eigen::Vector3d b(factor * xy.x(), factor * xy.y(), factor - xi_);
  const double n = b.norm();
  if (!(n > 0.0)) return false;
  *bearing = b / n;
  return true;
}

// ---------------------------------------------------------------- Equidistant

Equidistant::Equidistant(int width, int height, double fx, double fy, double cx, double cy, double k1,
                         double k2, double k3, double k4)
    : CameraModel(width, height), fx_(fx), fy_(fy), cx_(cx), cy_(cy), k_(k1, k2, k3, k4) {
  CLIC_ASSERT(fx > 0.0 && fy > 0.0, "equidistant focal lengths must be positive");
  max_theta_ = FirstFold(k_);
  max_theta_d_ = ThetaD(k_, max_theta_);
}

std::vector<double> Equidistant::Intrinsics() const {
  return {fx_, fy_, cx_, cy_, k_[0], k_[1], k_[2], k_[3]};
}

/// x_d = s X, y_d = s Y with s = P(theta) a, P = theta_d / theta, a = theta / r (-> 1/Z as r -> 0):
///   d theta / d p = [(Z / |p|^2) n, -r / |p|^2] with n = [X Y] / r,
///   d a / d p = [(d a / d r) n, -1 / |p|^2],  d a / d r = (Z / |p|^2 - a) / r  (series -2 r / (3 Z^3)),
///   d s / d p = P'(theta) a d theta / d p + P d a / d p,
///   d xy_d / d p = s [1 0 0; 0 1 0] + [X; Y] d s / d p,  J = diag(fx, fy) * d xy_d / d p.
bool Equidistant::Project(const Eigen::Vector3d& p_c, Eigen::Vector2d* uv, Mat23* J) const {
  const double X = p_c.x(), Y = p_c.y(), Z = p_c.z();
  const double r2 = X * X + Y * Y, rho2 = r2 + Z * Z;
  if (!(rho2 > 0.0)) return false;
  const double r = std::sqrt(r2);
  const double theta = std::atan2(r, Z);
  if (!(theta < max_theta_)) return false;
  double a, da_dr;
  if (Z > 0.0 && r < kSeriesRatio * Z) {
    const double u = r / Z;
    a = (1.0 - u * u / 3.0) / Z;  // atan(u) / r; the next term u^4 / 5 is below 2e-17
    da_dr = -2.0 * r / (3.0 * Z * Z * Z);
  } else {
    a = theta / r;
    da_dr = (Z / rho2 - a) / r;
  }
  const double poly = Poly(k_, theta);
  const double s = poly * a;
  *uv = Eigen::Vector2d(fx_ * s * X + cx_, fy_ * s * Y + cy_);
  if (J != nullptr) {
    const double t2 = theta * theta;
    const double dpoly = 2.0 * theta * (k_[0] + t2 * (2.0 * k_[1] + t2 * (3.0 * k_[2] + t2 * 4.0 * k_[3])));
    const Eigen::Vector2d n = r > 0.0 ? Eigen::Vector2d(X / r, Y / r) : Eigen::Vector2d::Zero();
    Eigen::Vector3d dtheta, da;
    dtheta << (Z / rho2) * n, -r / rho2;
    da << da_dr * n, -1.0 / rho2;
    const Eigen::RowVector3d ds = (dpoly * a * dtheta + poly * da).transpose();
    Mat23 J_d = Eigen::Vector2d(X, Y) * ds;
    J_d(0, 0) += s;
    J_d(1, 1) += s;
    *J = Eigen::Vector2d(fx_, fy_).asDiagonal() * J_d;
  }
  return true;
}

bool Equidistant::Lift(const Eigen::Vector2d& uv, Eigen::Vector3d* bearing) const {
  const Eigen::Vector2d xy_d((uv.x() - cx_) / fx_, (uv.y() - cy_) / fy_);
  const double theta_d = xy_d.norm();
  if (!(theta_d < max_theta_d_)) return false;
  if (theta_d == 0.0) {
    *bearing = Eigen::Vector3d::UnitZ();
    return true;
  }
  double theta;
  if (!SolveTheta(k_, theta_d, max_theta_, &theta)) return false;
  const double k = std::sin(theta) / theta_d;
  *bearing = Eigen::Vector3d(k * xy_d.x(), k * xy_d.y(), std::cos(theta)).normalized();
  return true;
}

// ---------------------------------------------------------------- factory

std::unique_ptr<CameraModel> MakeCameraModel(const CameraParams& params, std::string* error) {
  const auto fail = [error](const std::string& message) -> std::unique_ptr<CameraModel> {
    if (error != nullptr) *error = message;
    return nullptr;
  };
  const ModelSpec* spec = FindSpec(params.model);
  if (spec == nullptr) {
    std::string known;
    for (const ModelSpec& s : kSpecs) known += std::string(known.empty() ? "" : ", ") + s.name;
    return fail("unknown camera model '" + params.model + "' (known: " + known + ")");
  }
  const std::string problem = Validate(*spec, params);
  if (!problem.empty()) return fail(problem);
  const std::vector<double>& v = params.intrinsics;
  const int w = params.width, h = params.height;
  const std::string name = spec->name;
  if (name == "pinhole") return std::make_unique<PinholeRadtan>(w, h, v[0], v[1], v[2], v[3]);
  if (name == "pinhole-radtan") {
    return std::make_unique<PinholeRadtan>(w, h, v[0], v[1], v[2], v[3], Radtan{v[4], v[5], v[6], v[7]});
  }
  if (name == "mei") return std::make_unique<Mei>(w, h, v[0], Radtan{v[1], v[2], v[3], v[4]}, v[5], v[6], v[7], v[8]);
  return std::make_unique<Equidistant>(w, h, v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7]);
}

}  // namespace clic::visual
