#pragma once
/// Ground-truth motion for the simulator: smooth platform trajectories (x forward, y left, z up)
/// that start with a still period, and the replay of a recorded trajectory.
///
/// Each generator is an analytic function F(m) of a "motion time" m; the pose at time t is
/// F(warp(t)) with warp(t) = 0 while standing still and a C2 ramp to warp'(t) = 1 over
/// `ramp_s` seconds after it, so velocity and acceleration start from zero continuously.
#include <string>
#include <vector>

#include "clic/spline/fit.h"

namespace clic::sim {

/// kHairpin: a vehicle driving out along y = 0, a U-turn to the right and back along y = -12, so
/// that the return lane passes the first one 12 m away without revisiting it (a false-loop test).
/// kStraight: a vehicle on a straight road along +x (the tunnel, the highway).
/// kDroneStraight: a multirotor flying along +x, weaving (the corridor).
enum class MotionKind { kVehicle, kHandheld, kDrone, kHairpin, kReplay, kStraight, kDroneStraight };

struct MotionOptions {
  MotionKind kind = MotionKind::kDrone;
  /// Total duration including the still period (s).
  double duration_s = 60.0;
  uint32_t seed = 1;
  /// Standing still at the start (s), then a smooth start over ramp_s.
  double still_s = 2.0;
  double ramp_s = 2.0;
  /// Cruise speed (m/s); 0 selects the kind's default (vehicle and hairpin 2.5, handheld 1.3,
  /// drone and drone_straight 1.5, straight 5).
  double speed = 0.0;
  /// Handheld: peak amplitude scale of the shaking (1 gives angular rates up to ~3 rad/s).
  double shake = 1.0;
  /// Vehicle and handheld: the closed loop is driven this many times; its length is the path
  /// length over laps. With more than one lap every lap ends exactly where it began (given a path
  /// longer than the shortest loop: vehicle 60 m, handheld 30 m).
  int laps = 1;
  /// High-frequency jitter on top of every motion (0: none), as hands, footsteps and a frame's
  /// vibration add to a real platform: per axis six sinusoids at 4-16 Hz, each turning at up to
  /// 0.25 * jitter rad/s, and six at 6-20 Hz shaking the position with up to 1.5 * jitter m/s^2
  /// (half of it sideways), with random phases, faded in with the motion. Beyond what the
  /// estimator's 0.03 s spline can follow: a real motion is never exactly a spline.
  double jitter = 0.0;
  /// Replay: TUM file (t x y z qx qy qz qw) of a body pose with z along gravity.
  std::string replay_file;
};

/// Platform poses sampled at `rate_hz` from t = 0 to duration_s (times in ns from 0).
/// Returns an empty vector and sets *error on failure (unreadable replay file, bad options).
std::vector<spline::TimedPose> GeneratePlatformMotion(const MotionOptions& options, double rate_hz,
                                                      std::string* error);

/// Parses "vehicle", "handheld", "drone", "hairpin", "straight", "drone_straight", "replay:FILE".
bool ParseMotion(const std::string& text, MotionOptions* options);

/// The C2 start ramp: 0 for t < still, then s'(t) rises smoothly from 0 to 1 over ramp seconds.
double WarpTime(double t, double still, double ramp);

}  // namespace clic::sim
