#pragma once
/// Seeded random spline knots and states for the factor tests, with the hard cases.
#include <random>
#include <string>
#include <vector>

#include "support/numeric.h"

namespace clic::test {

enum class RotationCase { kRandom, kZero, kNearPi };

inline std::string Name(RotationCase c) {
  return c == RotationCase::kRandom ? "random" : c == RotationCase::kZero ? "zero rotation" : "near pi";
}

/// n consecutive knots: rotations with increments per the case, positions a random walk.
struct Knots {
  std::vector<Eigen::Quaterniond> q;
  std::vector<Eigen::Vector3d> p;
  /// Parameter pointers of the 4 knots of segment s: rotations then positions.
  std::vector<double*> Segment(int s) {
    std::vector<double*> out;
    for (int m = 0; m < 4; ++m) out.push_back(q[s + m].coeffs().data());
    for (int m = 0; m < 4; ++m) out.push_back(p[s + m].data());
    return out;
  }
};

inline Knots RandomKnots(std::mt19937& rng, int n, RotationCase c) {
  Knots k;
  Eigen::Quaterniond q = c == RotationCase::kZero ? Eigen::Quaterniond::Identity() : RandomRotation(rng);
  Eigen::Vector3d p = RandomVector(rng, 3.0);
  std::uniform_real_distribution<double> angle(0.05, 1.5);
  for (int i = 0; i < n; ++i) {
    k.q.push_back(q);
    k.p.push_back(p);
    if (c == RotationCase::kRandom) q = so3::Plus(q, RandomRotationVector(rng, angle(rng)));
    if (c == RotationCase::kNearPi) q = so3::Plus(q, RandomRotationVector(rng, M_PI - 1e-3));
    p += RandomVector(rng, 0.2);
  }
  return k;
}

/// u values: at and near the knots, and inside.
inline std::vector<double> HardUs() { return {0.0, 1e-9, 0.37, 0.5, 1.0 - 1e-9, 1.0}; }

}  // namespace clic::test
