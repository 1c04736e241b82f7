#pragma once
// Test support: reads a trajectory file the estimator wrote (TUM, "s.nnnnnnnnn x y z qx qy qz qw").
#include <Eigen/Geometry>

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "clic/common/time.h"
#include "clic/spline/fit.h"

namespace clic::test {

/// "s.nnnnnnnnn" -> ns (the outputs' fixed 9 decimals), exactly.
inline int64_t StampNs(const std::string& field) {
  const size_t dot = field.find('.');
  return std::stoll(field.substr(0, dot)) * kNsPerSec + std::stoll(field.substr(dot + 1));
}

/// The poses of a TUM file and its comment lines ("# ...": the header, resets).
struct TumFile {
  std::vector<spline::TimedPose> poses;
  std::vector<std::string> comments;
};

inline TumFile ReadTum(const std::string& path) {
  TumFile f;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    if (line[0] == '#') {
      f.comments.push_back(line);
      continue;
    }
    std::istringstream is(line);
    std::string stamp;
    spline::TimedPose p;
    double qx, qy, qz, qw;
    is >> stamp >> p.p_w_b.x() >> p.p_w_b.y() >> p.p_w_b.z() >> qx >> qy >> qz >> qw;
    p.t_ns = StampNs(stamp);
    p.q_w_b = Eigen::Quaterniond(qw, qx, qy, qz);
    f.poses.push_back(p);
  }
  return f;
}

}  // namespace clic::test
