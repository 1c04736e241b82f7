#include "clic/visual/triangulation.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

namespace clic::visual {

std::optional<Eigen::Vector3d> TriangulateRays(const std::vector<Eigen::Isometry3d>& T_w_c,
                                               const std::vector<Eigen::Vector3d>& bearings) {
  if (T_w_c.size() != bearings.size() || T_w_c.size() < 2) return std::nullopt;
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < T_w_c.size(); ++i) {
    const Eigen::Vector3d d = (T_w_c[i].linear() * bearings[i]).normalized();
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - d * d.transpose();
    A += P;
    b += P * T_w_c[i].translation();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(A);
  if (!(eig.eigenvalues()(0) > 1e-9 * eig.eigenvalues()(2))) return std::nullopt;
  return eig.eigenvectors() * (eig.eigenvectors().transpose() * b).cwiseQuotient(eig.eigenvalues());
}

double MaxRayAngle(const std::vector<Eigen::Isometry3d>& T_w_c, const std::vector<Eigen::Vector3d>& bearings) {
  double best = 0.0;
  for (size_t i = 0; i < T_w_c.size(); ++i) {
    const Eigen::Vector3d di = (T_w_c[i].linear() * bearings[i]).normalized();
    for (size_t j = i + 1; j < T_w_c.size(); ++j) {
      const Eigen::Vector3d dj = (T_w_c[j].linear() * bearings[j]).normalized();
      best = std::max(best, std::atan2(di.cross(dj).norm(), di.dot(dj)));
    }
  }
  return best;
}

}  // namespace clic::visual
