#include "clic/lidar/degeneracy.h"

#include <Eigen/Eigenvalues>

namespace clic::lidar {

void PlaneInformation::Add(const Eigen::Vector3d& lever, const Eigen::Vector3d& n, double w) {
  Eigen::Matrix<double, 6, 1> j;
  j << lever.cross(n), n;
  info_.selfadjointView<Eigen::Upper>().rankUpdate(j, w);
  ++points_;
}

namespace {

/// The smallest eigenpair of a symmetric 3x3 block, with its ratio to the largest eigenvalue.
WeakDirection Weakest(const Eigen::Matrix3d& block, Eigen::Vector3d* eigenvalues) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(block);
  WeakDirection d;
  *eigenvalues = es.eigenvalues().cwiseMax(0.0);  // ascending; round-off below zero is zero
  d.axis = es.eigenvectors().col(0).normalized();
  d.eigenvalue = (*eigenvalues)(0);
  d.ratio = (*eigenvalues)(2) > 0.0 ? (*eigenvalues)(0) / (*eigenvalues)(2) : 0.0;
  return d;
}

}  // namespace

Localizability PlaneInformation::Analyze() const {
  Localizability out;
  out.points = points_;
  const Eigen::Matrix<double, 6, 6> full = info_.selfadjointView<Eigen::Upper>();
  out.rotation = Weakest(full.topLeftCorner<3, 3>(), &out.rotation_eigenvalues);
  out.translation = Weakest(full.bottomRightCorner<3, 3>(), &out.translation_eigenvalues);
  return out;
}

}  // namespace clic::lidar
