#include "clic/lidar/degeneracy.h"

#include <Eigen/Eigenvalues>
#include <cmath>

namespace clic::lidar {

void PlaneInformation::Add(const Eigen::Vector3d& lever, const Eigen::Vector3d& n, double w) {
  Eigen::Matrix<double, 6, 1> j;
  j << lever.cross(n), n;
  info_.selfadjointView<Eigen::Upper>().rankUpdate(j, w);
  ++points_;
}

namespace {

/// The smallest eigenpair of a symmetric 3x3 block, with its ratio to the largest eigenvalue.
WeakDirection Weakest(const Eigen::Matrix3d& block, Eigen::Vector3d* eigenvalues, Eigen::Matrix3d* axes = nullptr) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(block);
  if (axes) *axes = es.eigenvectors();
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
  out.translation = Weakest(full.bottomRightCorner<3, 3>(), &out.translation_eigenvalues, &out.translation_axes);
  return out;
}

Eigen::Matrix<double, 3, Eigen::Dynamic> DegenerateTranslations(const Localizability& l, double min_ratio) {
  const double strongest = l.translation_eigenvalues(2);
  int k = 0;
  while (k < 2 && !(l.translation_eigenvalues(k) >= min_ratio * strongest)) ++k;
  if (strongest <= 0.0) k = 0;  // no information at all: nothing to remap against
  return l.translation_axes.leftCols(k);
}

Plane RemoveAxes(const Plane& plane, const Eigen::Vector3d& p_w, const Eigen::Matrix<double, 3, Eigen::Dynamic>& axes,
                 double max_cos) {
  if (axes.cols() == 0) return plane;
  const Eigen::VectorXd along = axes.transpose() * plane.normal;
  if (along.norm() >= max_cos) return plane;
  const Eigen::Vector3d foot = p_w - (plane.normal.dot(p_w) + plane.d) * plane.normal;
  Plane out;
  out.normal = (plane.normal - axes * along).normalized();
  out.d = -out.normal.dot(foot);
  return out;
}

}  // namespace clic::lidar
