// clic_spline_demo: fits the continuous-time trajectory (cubic split B-spline) to a motion and
// shows what the estimator will query from it.
//
//   clic_spline_demo [--tum FILE] [--dt SECONDS] [--out FILE]
//
// Without --tum it uses a built-in 20 s synthetic motion (a figure eight with roll/pitch shaking).
// --out writes the fitted spline sampled at 100 Hz as a TUM file (t x y z qx qy qz qw).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include "clic/spline/fit.h"

namespace {

using clic::spline::TimedPose;

struct Args {
  std::string tum;
  std::string out;
  double dt = 0.03;
};

bool ParseArgs(int argc, char** argv, Args* args) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--tum" && has_value) {
      args->tum = argv[++i];
    } else if (a == "--out" && has_value) {
      args->out = argv[++i];
    } else if (a == "--dt" && has_value) {
      args->dt = std::atof(argv[++i]);
    } else {
      std::cerr << "usage: clic_spline_demo [--tum FILE] [--dt SECONDS] [--out FILE]\n"
                << "unknown or incomplete argument: " << a << "\n";
      return false;
    }
  }
  if (!(args->dt > 0.0)) {
    std::cerr << "--dt must be positive\n";
    return false;
  }
  return true;
}

/// TUM lines "t x y z qx qy qz qw [...]"; '#' starts a comment.
std::vector<TimedPose> ReadTum(const std::string& path) {
  std::vector<TimedPose> out;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    double t, x, y, z, qx, qy, qz, qw;
    if (!(ls >> t >> x >> y >> z >> qx >> qy >> qz >> qw)) continue;
    TimedPose p;
    p.t_ns = clic::SecToNs(t);
    p.p_w_b = Eigen::Vector3d(x, y, z);
    p.q_w_b = Eigen::Quaterniond(qw, qx, qy, qz).normalized();
    out.push_back(p);
  }
  return out;
}

/// 20 s at 200 Hz: 2 s still, then a figure eight with heading-aligned yaw and roll/pitch shaking.
std::vector<TimedPose> SyntheticMotion() {
  std::vector<TimedPose> out;
  for (int k = 0; k <= 4000; ++k) {
    const double t = k * 0.005;
    const double s = std::max(0.0, t - 2.0);
    const double r = std::min(1.0, s / 2.0);
    const double ramp = r * r * r * (10.0 - 15.0 * r + 6.0 * r * r);  // C2 start from standing still
    TimedPose p;
    p.t_ns = clic::SecToNs(t);
    p.p_w_b = ramp * Eigen::Vector3d(4.0 * std::sin(0.4 * s), 2.0 * std::sin(0.8 * s), 0.3 * std::sin(0.5 * s));
    const Eigen::Vector3d rpy = ramp * Eigen::Vector3d(0.3 * std::sin(3.0 * s), 0.2 * std::sin(2.3 * s), 0.6 * s);
    p.q_w_b = Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
              Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
              Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX());
    out.push_back(p);
  }
  return out;
}

void WriteTum(const clic::spline::CubicTrajectory& traj, const std::string& path) {
  std::ofstream out(path);
  out.setf(std::ios::fixed);
  out.precision(9);
  for (int64_t t = traj.MinTimeNs(); t <= traj.MaxTimeNs(); t += 10000000) {
    const auto pose = traj.PoseAt(t);
    const Eigen::Quaterniond& q = pose->q_w_b;
    out << clic::NsToSec(t) << ' ' << pose->p_w_b.x() << ' ' << pose->p_w_b.y() << ' '
        << pose->p_w_b.z() << ' ' << q.x() << ' ' << q.y() << ' ' << q.z() << ' ' << q.w() << '\n';
  }
}

std::string ToString(const Eigen::Vector3d& v) {
  char buf[96];
  std::snprintf(buf, sizeof(buf), " [%9.4f %9.4f %9.4f]", v.x(), v.y(), v.z());
  return buf;
}

void PrintQueries(const clic::spline::CubicTrajectory& traj) {
  const int64_t t = traj.MinTimeNs() + (traj.MaxTimeNs() - traj.MinTimeNs()) / 2;
  const Eigen::Vector3d g(0.0, 0.0, -9.81);
  const Eigen::Quaterniond q = *traj.Rotation(t);
  const Eigen::Vector3d f = q.conjugate() * (*traj.Acceleration(t) - g);  // Eq. (9)
  std::printf("queries at t = %.3f s:\n", clic::NsToSec(t));
  std::printf("  position      %s m\n", ToString(*traj.Position(t)).c_str());
  std::printf("  velocity      %s m/s (world)\n", ToString(*traj.Velocity(t)).c_str());
  std::printf("  acceleration  %s m/s^2 (world)\n", ToString(*traj.Acceleration(t)).c_str());
  std::printf("  specific force%s m/s^2 (body, Eq. 9)\n", ToString(f).c_str());
  std::printf("  angular vel.  %s rad/s (body, Eq. 10)\n", ToString(*traj.AngularVelocity(t)).c_str());
  std::printf("  angular acc.  %s rad/s^2 (body)\n", ToString(*traj.AngularAcceleration(t)).c_str());
}

}  // namespace

int main(int argc, char** argv) {
  Args args;
  if (!ParseArgs(argc, argv, &args)) return 2;
  const std::vector<TimedPose> samples = args.tum.empty() ? SyntheticMotion() : ReadTum(args.tum);
  std::printf("motion: %s, %zu poses\n", args.tum.empty() ? "built-in synthetic" : args.tum.c_str(),
              samples.size());
  clic::spline::FitOptions options;
  options.dt_ns = clic::SecToNs(args.dt);
  clic::spline::FitReport report;
  const auto start = std::chrono::steady_clock::now();
  const auto traj = clic::spline::FitTrajectory(samples, options, &report);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (!traj) {
    std::fprintf(stderr, "fit failed: need >= 2 poses with strictly increasing stamps\n");
    return 1;
  }
  std::printf("fit: %zu knots at dt = %.3f s, %d Gauss-Newton iterations, %.3f s\n", report.num_knots,
              args.dt, report.iterations, secs);
  std::printf("fit residual: position RMS %.2e m (max %.2e), rotation RMS %.2e rad (max %.2e)\n",
              report.rms_position_m, report.max_position_m, report.rms_rotation_rad,
              report.max_rotation_rad);
  PrintQueries(*traj);
  if (!args.out.empty()) {
    WriteTum(*traj, args.out);
    std::printf("wrote %s (100 Hz)\n", args.out.c_str());
  }
  return 0;
}
