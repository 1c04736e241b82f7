#include "clic/sim/motion.h"

#include <cmath>
#include <fstream>
#include <functional>
#include <memory>
#include <optional>
#include <random>
#include <sstream>

#include "clic/lie/so3.h"

namespace clic::sim {
namespace {

using spline::TimedPose;

/// warp(t) and its first two derivatives.
struct Warp {
  double w, dw, ddw;
};

Warp WarpDerivatives(double t, double still, double ramp) {
  const double tau = t - still;
  if (tau <= 0.0) return {0.0, 0.0, 0.0};
  if (tau >= ramp) return {0.5 * ramp + (tau - ramp), 1.0, 0.0};
  const double x = tau / ramp;
  const double x2 = x * x, x3 = x2 * x;
  return {ramp * x3 * x * (2.5 - 3.0 * x + x2), x3 * (10.0 - 15.0 * x + 6.0 * x2),
          (30.0 * x2 - 60.0 * x3 + 30.0 * x3 * x) / ramp};
}

/// A pose and the world acceleration of an analytic motion at motion time m (for attitude models).
using PoseFn = std::function<TimedPose(double m, const Warp& warp)>;

Eigen::Quaterniond Rpy(double roll, double pitch, double yaw) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                            Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                            Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()));
}

/// A smooth closed loop in the plane: P(theta) = r(theta) [cos, e sin], with two harmonics.
struct Loop {
  double r0 = 20.0, a2 = 0.1, a3 = 0.05, p2 = 0.0, p3 = 0.0, ecc = 0.8;
  Eigen::Vector2d P(double th) const {
    const double r = r0 * (1.0 + a2 * std::cos(2.0 * th + p2) + a3 * std::cos(3.0 * th + p3));
    return Eigen::Vector2d(r * std::cos(th), ecc * r * std::sin(th)) - Eigen::Vector2d(r0 * (1.0 + a2 * std::cos(p2) + a3 * std::cos(p3)), 0.0);
  }
  Eigen::Vector2d dP(double th) const {
    const double r = r0 * (1.0 + a2 * std::cos(2.0 * th + p2) + a3 * std::cos(3.0 * th + p3));
    const double dr = -r0 * (2.0 * a2 * std::sin(2.0 * th + p2) + 3.0 * a3 * std::sin(3.0 * th + p3));
    return Eigen::Vector2d(dr * std::cos(th) - r * std::sin(th), ecc * (dr * std::sin(th) + r * std::cos(th)));
  }
  double Length() const {
    double len = 0.0;
    for (int i = 0; i < 2000; ++i) len += dP((i + 0.5) * 2.0 * M_PI / 2000.0).norm() * 2.0 * M_PI / 2000.0;
    return len;
  }
};

/// theta(m) along a loop at speed v(m), by RK4 on d theta/dm = v / |P'(theta)| on a fine grid, with
/// cubic Hermite interpolation (the derivative is known), so the path is smooth in m.
class LoopProgress {
 public:
  LoopProgress(const Loop& loop, std::function<double(double)> speed, double m_max) : loop_(loop), speed_(std::move(speed)) {
    theta_.push_back(0.0);
    for (double m = 0.0; m < m_max + 2 * kStep; m += kStep) {
      const double th = theta_.back();
      const double k1 = Rate(m, th), k2 = Rate(m + 0.5 * kStep, th + 0.5 * kStep * k1);
      const double k3 = Rate(m + 0.5 * kStep, th + 0.5 * kStep * k2), k4 = Rate(m + kStep, th + kStep * k3);
      theta_.push_back(th + kStep / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4));
    }
  }
  double Theta(double m) const {
    const double x = std::max(0.0, m) / kStep;
    const size_t i = std::min(static_cast<size_t>(x), theta_.size() - 2);
    const double s = x - static_cast<double>(i);
    const double y0 = theta_[i], y1 = theta_[i + 1];
    const double d0 = Rate(i * kStep, y0) * kStep, d1 = Rate((i + 1) * kStep, y1) * kStep;
    const double s2 = s * s, s3 = s2 * s;
    return (2 * s3 - 3 * s2 + 1) * y0 + (s3 - 2 * s2 + s) * d0 + (-2 * s3 + 3 * s2) * y1 + (s3 - s2) * d1;
  }

 private:
  static constexpr double kStep = 0.005;
  double Rate(double m, double th) const { return speed_(m) / loop_.dP(th).norm(); }
  Loop loop_;
  std::function<double(double)> speed_;
  std::vector<double> theta_;
};

Loop RandomLoop(std::mt19937& rng, double length) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Loop loop;
  loop.a2 = 0.05 + 0.1 * u(rng);
  loop.a3 = 0.03 + 0.05 * u(rng);
  loop.p2 = 2 * M_PI * u(rng);
  loop.p3 = 2 * M_PI * u(rng);
  loop.ecc = 0.6 + 0.3 * u(rng);
  loop.r0 = 1.0;
  loop.r0 = length / loop.Length();
  return loop;
}

/// Sums of sinusoids (angles in rad), faded in after the start.
struct Shake {
  double amp[3][3], freq[3][3], phase[3][3];
  Eigen::Vector3d At(double m) const {
    Eigen::Vector3d out = Eigen::Vector3d::Zero();
    for (int axis = 0; axis < 3; ++axis) {
      for (int k = 0; k < 3; ++k) out[axis] += amp[axis][k] * std::sin(2 * M_PI * freq[axis][k] * m + phase[axis][k]);
    }
    return out;
  }
};

Shake RandomShake(std::mt19937& rng, double scale, double base_amp, const double (&freqs)[3]) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Shake s;
  const double amps[3] = {1.0, 0.65, 0.42};
  for (int axis = 0; axis < 3; ++axis) {
    for (int k = 0; k < 3; ++k) {
      s.amp[axis][k] = scale * base_amp * amps[k] * (axis == 2 ? 0.7 : 1.0) * (0.8 + 0.4 * u(rng));
      s.freq[axis][k] = freqs[k] * (0.8 + 0.4 * u(rng));
      s.phase[axis][k] = 2 * M_PI * u(rng);
    }
  }
  return s;
}

double MovingTime(const MotionOptions& o) { return WarpTime(o.duration_s, o.still_s, o.ramp_s); }

/// MotionOptions::jitter: sums of sinusoids on the rotation (rad, about the body axes) and the
/// position (m, world), drawn from their own generator (the motion's draws stay as they were).
struct Jitter {
  static constexpr int kTerms = 6;
  double rot_amp[3][kTerms], rot_freq[3][kTerms], rot_phase[3][kTerms];
  double pos_amp[3][kTerms], pos_freq[3][kTerms], pos_phase[3][kTerms];
  static Jitter Random(uint32_t seed, double scale) {
    std::mt19937 rng(seed * 2654435761U + 97U);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    Jitter j;
    for (int axis = 0; axis < 3; ++axis) {
      for (int k = 0; k < kTerms; ++k) {
        j.rot_freq[axis][k] = 4.0 + 12.0 * u(rng);
        j.rot_amp[axis][k] = scale * 0.25 * u(rng) / (2 * M_PI * j.rot_freq[axis][k]);  // rate amplitude <= 0.25 scale
        j.rot_phase[axis][k] = 2 * M_PI * u(rng);
        j.pos_freq[axis][k] = 6.0 + 14.0 * u(rng);
        const double w = 2 * M_PI * j.pos_freq[axis][k];
        j.pos_amp[axis][k] = scale * (axis == 2 ? 1.5 : 0.75) * u(rng) / (w * w);  // acceleration amplitude
        j.pos_phase[axis][k] = 2 * M_PI * u(rng);
      }
    }
    return j;
  }
  static Eigen::Vector3d Sum(const double (&amp)[3][kTerms], const double (&freq)[3][kTerms],
                             const double (&phase)[3][kTerms], double t) {
    Eigen::Vector3d out = Eigen::Vector3d::Zero();
    for (int axis = 0; axis < 3; ++axis) {
      for (int k = 0; k < kTerms; ++k) out[axis] += amp[axis][k] * std::sin(2 * M_PI * freq[axis][k] * t + phase[axis][k]);
    }
    return out;
  }
  void Apply(double t, double fade, TimedPose* p) const {
    p->p_w_b += fade * Sum(pos_amp, pos_freq, pos_phase, t);
    p->q_w_b = (p->q_w_b * so3::Exp((fade * Sum(rot_amp, rot_freq, rot_phase, t)).eval())).normalized();
  }
};

/// The period of a speed modulation over `laps` laps of m_max / laps each. With several laps a
/// whole number of periods fits in a lap, so every lap covers the loop length and ends where it
/// began; a single lap keeps the nominal period, as the sequences of earlier versions did (their
/// end misses the start by the modulation's net advance, up to ~1.5 m).
double LapPeriod(double period, double m_max, int laps) {
  if (laps == 1) return period;
  const double lap = m_max / laps;
  return lap / std::max(1.0, std::round(lap / period));
}

/// A car at (xy, yaw) on flat ground, with the small suspension vibration of the vehicle motions
/// (f1: its roll frequency, Hz), only while moving (fade = warp').
TimedPose VehiclePose(const Eigen::Vector2d& xy, double yaw, double m, double fade, double f1) {
  TimedPose p;
  p.p_w_b = Eigen::Vector3d(xy.x(), xy.y(), 0.8 + fade * 0.004 * std::sin(2 * M_PI * 2.3 * m));
  p.q_w_b = Rpy(fade * 0.006 * std::sin(2 * M_PI * f1 * m), fade * 0.008 * std::sin(2 * M_PI * 0.9 * f1 * m + 1.0),
                yaw);
  return p;
}

PoseFn VehicleMotion(const MotionOptions& o, std::mt19937& rng) {
  const double v = o.speed > 0 ? o.speed : 2.5;
  const double m_max = MovingTime(o);
  const Loop loop = RandomLoop(rng, std::max(60.0, v * m_max) / o.laps);
  const double period = LapPeriod(23.0, m_max, o.laps);
  auto progress = std::make_shared<LoopProgress>(
      loop, [v, period](double m) { return v * (1.0 + 0.08 * std::sin(2 * M_PI * m / period)); }, m_max);
  const double f1 = 1.3 + 0.4 * std::uniform_real_distribution<double>(0, 1)(rng);
  return [loop, progress, f1](double m, const Warp& w) {
    const double th = progress->Theta(m);
    const Eigen::Vector2d d = loop.dP(th);
    return VehiclePose(loop.P(th), std::atan2(d.y(), d.x()), m, w.dw, f1);
  };
}

PoseFn HandheldMotion(const MotionOptions& o, std::mt19937& rng) {
  const double v = o.speed > 0 ? o.speed : 1.3;
  const double m_max = MovingTime(o);
  const Loop loop = RandomLoop(rng, std::max(30.0, v * m_max) / o.laps);
  const double period = LapPeriod(17.0, m_max, o.laps);
  auto progress = std::make_shared<LoopProgress>(
      loop, [v, period](double m) { return v * (1.0 + 0.1 * std::sin(2 * M_PI * m / period)); }, m_max);
  const double freqs[3] = {1.3, 2.1, 3.4};
  const Shake shake = RandomShake(rng, o.shake, 0.12, freqs);
  const double step_hz = 1.8 + 0.2 * std::uniform_real_distribution<double>(0, 1)(rng);
  return [loop, progress, shake, step_hz](double m, const Warp& w) {
    const double th = progress->Theta(m);
    const Eigen::Vector2d d = loop.dP(th).normalized();
    const double fade = w.dw;
    const Eigen::Vector3d a = fade * shake.At(m);
    const double bob = fade * 0.03 * std::sin(2 * M_PI * step_hz * m);
    const double sway = fade * 0.025 * std::sin(M_PI * step_hz * m);
    TimedPose p;
    p.p_w_b = Eigen::Vector3d(loop.P(th).x() - sway * d.y(), loop.P(th).y() + sway * d.x(), 1.4 + bob);
    p.q_w_b = Rpy(a.x(), 0.1 + a.y(), std::atan2(d.y(), d.x()) + a.z());
    return p;
  };
}

/// A U-turn to the right by arc length s from its start (at the origin, heading +x), ending
/// heading -x at y = -offset. Its curvature rises over `ramp` metres as a smoothstep to k, stays
/// at k and falls back as the mirror image, so the yaw rate is C1 (no angular-acceleration step
/// where a circle would meet the straights). The turn is symmetric about the line y = -offset / 2
/// through the arc's centre; k is solved for that centre.
class UTurn {
 public:
  UTurn(double offset, double ramp) : ramp_(ramp) {
    double lo = 1e-3, hi = M_PI / ramp;  // at hi the ramps alone turn by pi
    for (int i = 0; i < 100; ++i) {
      k_ = 0.5 * (lo + hi);
      (Center().y() < -0.5 * offset ? lo : hi) = k_;
    }
    arc_ = M_PI / k_ - ramp_;
    center_ = Center();
  }
  double Length() const { return 2.0 * ramp_ + arc_; }
  /// The radius of the constant-curvature arc (m).
  double Radius() const { return 1.0 / k_; }
  /// Position at s in [0, Length()] and the heading, unwrapped from 0 to -pi.
  Eigen::Vector2d At(double s, double* heading) const {
    if (s <= ramp_) {
      *heading = RampHeading(s);
      return Ramp(s);
    }
    const double back = Length() - s;  // the exit ramp mirrors the entry ramp about y = centre.y
    if (back <= ramp_) {
      *heading = -M_PI - RampHeading(back);
      const Eigen::Vector2d q = Ramp(back);
      return Eigen::Vector2d(q.x(), 2.0 * center_.y() - q.y());
    }
    *heading = RampHeading(ramp_) - k_ * (s - ramp_);
    return center_ + Radius() * Eigen::Vector2d(-std::sin(*heading), std::cos(*heading));
  }

 private:
  /// Heading on the entry ramp: minus the integral of k (3 u^2 - 2 u^3), u = s / ramp.
  double RampHeading(double s) const {
    const double u = s / ramp_;
    return -k_ * ramp_ * u * u * u * (1.0 - 0.5 * u);
  }
  /// Position on the entry ramp: the integral of (cos, sin)(heading) by 5-point Gauss-Legendre
  /// (the heading is a quartic below 0.3 rad: the error is 5e-8 m against a fine midpoint rule).
  Eigen::Vector2d Ramp(double s) const {
    static constexpr double kNode[5] = {-0.9061798459386640, -0.5384693101056831, 0.0, 0.5384693101056831,
                                        0.9061798459386640};
    static constexpr double kWeight[5] = {0.2369268850561891, 0.4786286704993665, 0.5688888888888889,
                                          0.4786286704993665, 0.2369268850561891};
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    for (int i = 0; i < 5; ++i) {
      const double h = RampHeading(0.5 * s * (1.0 + kNode[i]));
      sum += kWeight[i] * Eigen::Vector2d(std::cos(h), std::sin(h));
    }
    return 0.5 * s * sum;
  }
  /// Centre of the arc: at the end of the entry ramp, a radius to the right of the heading.
  Eigen::Vector2d Center() const {
    const double h = RampHeading(ramp_);
    return Ramp(ramp_) + Eigen::Vector2d(std::sin(h), -std::cos(h)) / k_;
  }

  double ramp_, k_ = 0.0, arc_ = 0.0;
  Eigen::Vector2d center_ = Eigen::Vector2d::Zero();
};

/// Out along y = 0 for a length L, the U-turn to y = -12 and back to x = 0 at constant speed; L is
/// what the moving time covers. The curvature ramps over 3 m: the arc's radius is 5.96 m, the turn
/// 21.7 m long (a half circle: 18.8 m) and it reaches 7.46 m past the lanes' end; at 2.5 m/s the
/// yaw acceleration peaks at 0.5 rad/s^2. Empty (with *error) if the lanes would be under 20 m.
PoseFn HairpinMotion(const MotionOptions& o, std::mt19937& rng, std::string* error) {
  const double v = o.speed > 0 ? o.speed : 2.5;
  const double offset = 12.0;
  const UTurn turn(offset, 3.0);
  const double lane = 0.5 * (v * MovingTime(o) - turn.Length());
  if (lane < 20.0) {
    std::ostringstream os;
    os.setf(std::ios::fixed);
    os.precision(1);
    os << "motion: hairpin lanes of " << lane << " m; 20 m need --duration "
       << o.still_s + 0.5 * o.ramp_s + (40.0 + turn.Length()) / v << " at " << v << " m/s";
    *error = os.str();
    return nullptr;
  }
  const double f1 = 1.3 + 0.4 * std::uniform_real_distribution<double>(0, 1)(rng);
  return [turn, lane, offset, v, f1](double m, const Warp& w) {
    const double s = v * m;
    double yaw = 0.0;
    Eigen::Vector2d xy(s, 0.0);
    if (s > lane + turn.Length()) {
      yaw = -M_PI;
      xy = Eigen::Vector2d(2.0 * lane + turn.Length() - s, -offset);
    } else if (s > lane) {
      xy = Eigen::Vector2d(lane, 0.0) + turn.At(s - lane, &yaw);
    }
    return VehiclePose(xy, yaw, m, w.dw, f1);
  };
}

/// A vehicle on a straight road along +x (5 m/s by default) weaving gently across its lane (0.2-0.4
/// m over 80-140 m of road), for the tunnel and the highway.
PoseFn StraightMotion(const MotionOptions& o, std::mt19937& rng) {
  const double v = o.speed > 0 ? o.speed : 5.0;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double amp = 0.2 + 0.2 * u(rng), wave = 2 * M_PI / (80.0 + 60.0 * u(rng)), phase = 2 * M_PI * u(rng);
  const double f1 = 1.3 + 0.4 * u(rng);
  return [=](double m, const Warp& w) {
    const double s = v * m;
    const Eigen::Vector2d xy(s, amp * (std::sin(wave * s + phase) - std::sin(phase)));
    const double yaw = std::atan(amp * wave * std::cos(wave * s + phase));
    return VehiclePose(xy, yaw, m, w.dw, f1);
  };
}

/// A multirotor's attitude for a world acceleration and a yaw (differential flatness: the thrust
/// axis is along a - g).
Eigen::Quaterniond MultirotorAttitude(const Eigen::Vector3d& a_world, double yaw) {
  const Eigen::Vector3d z_b = (a_world + Eigen::Vector3d(0, 0, 9.81)).normalized();
  const Eigen::Vector3d x_c(std::cos(yaw), std::sin(yaw), 0.0);
  const Eigen::Vector3d y_b = z_b.cross(x_c).normalized();
  Eigen::Matrix3d r;
  r << y_b.cross(z_b), y_b, z_b;
  return Eigen::Quaterniond(r);
}

/// A drone flying along +x (1.5 m/s by default, for the corridor): weaving up to 0.8-1.2 m to
/// each side over 14-20 s, climbing and sinking 0.3 m about 1.6 m over 9-13 s, the heading
/// swinging 0.2-0.35 rad over 11-17 s.
PoseFn DroneStraightMotion(const MotionOptions& o, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double v = o.speed > 0 ? o.speed : 1.5;
  const double ay = 0.8 + 0.4 * u(rng), wy = 2 * M_PI / (14.0 + 6.0 * u(rng)), py = 2 * M_PI * u(rng);
  const double az = 0.3, wz = 2 * M_PI / (9.0 + 4.0 * u(rng)), pz = 2 * M_PI * u(rng), z0 = 1.6;
  const double yaw_amp = 0.2 + 0.15 * u(rng), wyaw = 2 * M_PI / (11.0 + 6.0 * u(rng));
  return [=](double m, const Warp& w) {
    const Eigen::Vector3d pos(v * m, ay * (std::sin(wy * m + py) - std::sin(py)), z0 + az * std::sin(wz * m + pz));
    const Eigen::Vector3d vel(v, ay * wy * std::cos(wy * m + py), az * wz * std::cos(wz * m + pz));
    const Eigen::Vector3d acc(0.0, -ay * wy * wy * std::sin(wy * m + py), -az * wz * wz * std::sin(wz * m + pz));
    TimedPose p;
    p.p_w_b = pos;
    p.q_w_b = MultirotorAttitude(acc * w.dw * w.dw + vel * w.ddw, yaw_amp * std::sin(wyaw * m));
    return p;
  };
}

PoseFn DroneMotion(const MotionOptions& o, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double scale = (o.speed > 0 ? o.speed : 1.5) / 1.5;
  const double ax = 8.0, ay = 5.0, az = 1.0, z0 = 2.2;
  const double wx = scale * 2 * M_PI / 33.0, wy = scale * 2 * M_PI / 21.0, wz = scale * 2 * M_PI / 13.0;
  const double py = 2 * M_PI * u(rng), pz = 2 * M_PI * u(rng), yaw_amp = 0.6 + 0.4 * u(rng);
  return [=](double m, const Warp& w) {
    const Eigen::Vector3d pos(ax * std::sin(wx * m), ay * std::sin(wy * m + py), z0 + az * std::sin(wz * m + pz));
    const Eigen::Vector3d vel(ax * wx * std::cos(wx * m), ay * wy * std::cos(wy * m + py), az * wz * std::cos(wz * m + pz));
    const Eigen::Vector3d acc(-ax * wx * wx * std::sin(wx * m), -ay * wy * wy * std::sin(wy * m + py),
                              -az * wz * wz * std::sin(wz * m + pz));
    // World acceleration of F(warp(t)): F'' w'^2 + F' w''.
    const Eigen::Vector3d a_world = acc * w.dw * w.dw + vel * w.ddw;
    const double yaw = yaw_amp * std::sin(2 * M_PI * m / 27.0);
    TimedPose p;
    p.p_w_b = pos;
    p.q_w_b = MultirotorAttitude(a_world, yaw);
    return p;
  };
}

/// Reads a TUM file; returns false with a message naming the line on a bad line.
bool ReadTum(const std::string& path, std::vector<TimedPose>* out, std::string* error) {
  std::ifstream in(path);
  if (!in) {
    *error = "replay: cannot open " + path;
    return false;
  }
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    double t, x, y, z, qx, qy, qz, qw;
    if (!(ls >> t >> x >> y >> z >> qx >> qy >> qz >> qw)) {
      *error = "replay: " + path + ":" + std::to_string(number) + ": expected 't x y z qx qy qz qw'";
      return false;
    }
    TimedPose p;
    p.t_ns = SecToNs(t);
    p.p_w_b = Eigen::Vector3d(x, y, z);
    p.q_w_b = Eigen::Quaterniond(qw, qx, qy, qz).normalized();
    if (!out->empty() && p.t_ns <= out->back().t_ns) continue;  // drop duplicated stamps
    out->push_back(p);
  }
  if (out->size() < 10) {
    *error = "replay: " + path + " has fewer than 10 poses";
    return false;
  }
  return true;
}

/// Replay: a smoothing spline (0.1 s knots) through the recorded poses, levelled and centred.
PoseFn ReplayMotion(const MotionOptions& o, std::string* error) {
  std::vector<TimedPose> poses;
  if (!ReadTum(o.replay_file, &poses, error)) return nullptr;
  const int64_t t0 = poses.front().t_ns;
  Eigen::Vector3d up = Eigen::Vector3d::Zero(), mean = Eigen::Vector3d::Zero();
  double z_min = 1e9;
  for (TimedPose& p : poses) {
    p.t_ns -= t0;
    up += p.q_w_b.conjugate() * Eigen::Vector3d::UnitZ();
    mean += p.p_w_b;
    z_min = std::min(z_min, p.p_w_b.z());
  }
  mean /= static_cast<double>(poses.size());
  const Eigen::Quaterniond fix = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), up.normalized());
  const Eigen::Vector3d shift(-mean.x(), -mean.y(), std::max(0.0, 0.5 - z_min));
  for (TimedPose& p : poses) {
    p.q_w_b = p.q_w_b * fix;
    p.p_w_b += shift;
  }
  const double span = NsToSec(poses.back().t_ns);
  if (MovingTime(o) > span) {
    *error = "replay: " + o.replay_file + " covers " + std::to_string(span) + " s of motion; --duration " +
             std::to_string(o.duration_s) + " needs " + std::to_string(MovingTime(o)) + " s (shorten --duration)";
    return nullptr;
  }
  spline::FitOptions fit;
  fit.dt_ns = 100000000;
  fit.regularization = 1e-4;
  const auto fitted = spline::FitTrajectory(poses, fit);
  if (!fitted) {
    *error = "replay: cannot fit a spline to " + o.replay_file;
    return nullptr;
  }
  auto traj = std::make_shared<spline::CubicTrajectory>(*fitted);
  return [traj](double m, const Warp&) {
    const int64_t t = std::clamp(SecToNs(m), traj->MinTimeNs(), traj->MaxTimeNs());
    const spline::Pose pose = *traj->PoseAt(t);
    return TimedPose{t, pose.q_w_b, pose.p_w_b};
  };
}

}  // namespace

double WarpTime(double t, double still, double ramp) { return WarpDerivatives(t, still, ramp).w; }

bool ParseMotion(const std::string& text, MotionOptions* options) {
  if (text == "vehicle") options->kind = MotionKind::kVehicle;
  else if (text == "handheld") options->kind = MotionKind::kHandheld;
  else if (text == "drone") options->kind = MotionKind::kDrone;
  else if (text == "hairpin") options->kind = MotionKind::kHairpin;
  else if (text == "straight") options->kind = MotionKind::kStraight;
  else if (text == "drone_straight") options->kind = MotionKind::kDroneStraight;
  else if (text.rfind("replay:", 0) == 0 && text.size() > 7) {
    options->kind = MotionKind::kReplay;
    options->replay_file = text.substr(7);
  } else {
    return false;
  }
  return true;
}

std::vector<TimedPose> GeneratePlatformMotion(const MotionOptions& o, double rate_hz, std::string* error) {
  if (!(o.duration_s > o.still_s) || !(rate_hz > 0) || o.still_s < 0 || !(o.ramp_s > 0)) {
    *error = "motion: need duration > still time, positive rate and ramp";
    return {};
  }
  if (o.laps < 1) {
    *error = "motion: laps must be at least 1, not " + std::to_string(o.laps);
    return {};
  }
  if (o.laps > 1 && o.kind != MotionKind::kVehicle && o.kind != MotionKind::kHandheld) {
    *error = "motion: laps apply to the vehicle and handheld loops only";
    return {};
  }
  std::mt19937 rng(o.seed * 747796405U + 2891336453U);
  PoseFn f;
  switch (o.kind) {
    case MotionKind::kVehicle: f = VehicleMotion(o, rng); break;
    case MotionKind::kHandheld: f = HandheldMotion(o, rng); break;
    case MotionKind::kDrone: f = DroneMotion(o, rng); break;
    case MotionKind::kHairpin: f = HairpinMotion(o, rng, error); break;
    case MotionKind::kStraight: f = StraightMotion(o, rng); break;
    case MotionKind::kDroneStraight: f = DroneStraightMotion(o, rng); break;
    case MotionKind::kReplay: f = ReplayMotion(o, error); break;
  }
  if (!f) return {};
  const std::optional<Jitter> jitter = o.jitter > 0.0 ? std::optional<Jitter>(Jitter::Random(o.seed, o.jitter)) : std::nullopt;
  std::vector<TimedPose> out;
  const int64_t n = static_cast<int64_t>(std::floor(o.duration_s * rate_hz + 1e-9));
  out.reserve(n + 1);
  for (int64_t k = 0; k <= n; ++k) {
    const double t = static_cast<double>(k) / rate_hz;
    const Warp w = WarpDerivatives(t, o.still_s, o.ramp_s);
    TimedPose p = f(w.w, w);
    if (jitter) jitter->Apply(t, w.dw, &p);  // the fade is C1: the jitter starts with zero rate
    p.t_ns = SecToNs(t);
    out.push_back(p);
  }
  return out;
}

}  // namespace clic::sim
