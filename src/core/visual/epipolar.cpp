#include "clic/visual/epipolar.h"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

namespace clic::visual {
namespace {

/// The essential matrix of 8 or more bearing pairs (f2^T E f1 = 0), least squares, projected to
/// the essential manifold.
Eigen::Matrix3d EssentialFromBearings(const std::vector<Eigen::Vector3d>& f1, const std::vector<Eigen::Vector3d>& f2,
                                      const std::vector<int>& idx) {
  Eigen::MatrixXd A(static_cast<Eigen::Index>(idx.size()), 9);
  for (size_t r = 0; r < idx.size(); ++r) {
    const Eigen::Vector3d& a = f1[static_cast<size_t>(idx[r])];
    const Eigen::Vector3d& b = f2[static_cast<size_t>(idx[r])];
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) A(static_cast<Eigen::Index>(r), 3 * i + j) = b(i) * a(j);
    }
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const Eigen::VectorXd e = svd.matrixV().col(8);
  Eigen::Matrix3d E;
  E << e(0), e(1), e(2), e(3), e(4), e(5), e(6), e(7), e(8);
  Eigen::JacobiSVD<Eigen::Matrix3d> s(E, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const double sigma = 0.5 * (s.singularValues()(0) + s.singularValues()(1));
  return s.matrixU() * Eigen::Vector3d(sigma, sigma, 0.0).asDiagonal() * s.matrixV().transpose();
}

/// Angular distance (rad, as sin) of each ray from the other's epipolar plane; the larger one.
double EpipolarError(const Eigen::Matrix3d& E, const Eigen::Vector3d& f1, const Eigen::Vector3d& f2) {
  const Eigen::Vector3d n2 = E * f1, n1 = E.transpose() * f2;
  const double d = std::abs(f2.dot(n2));
  const double a = n2.norm(), b = n1.norm();
  if (a < 1e-12 || b < 1e-12) return 0.0;  // degenerate E (no translation): consistent with every pair
  return std::max(d / a, d / b);
}

/// With the rotation known (g = R_cur_prev f1), the epipolar constraint f2 . (t x g) = 0 is
/// t . m = 0 for m = g x f2: the translation's direction from two pairs, t = m_i x m_j. The error
/// of a pair (as sin): the larger distance of either ray from the plane of t and the other.
double KnownRotationError(const Eigen::Vector3d& t, const Eigen::Vector3d& g, const Eigen::Vector3d& f2,
                          const Eigen::Vector3d& m) {
  const double d = std::abs(t.dot(m));
  const double a = t.cross(g).norm(), b = t.cross(f2).norm();
  if (a < 1e-12 || b < 1e-12) return m.norm();  // on the epipole: only the rotation can be checked
  return std::max(d / a, d / b);
}

/// A translation fitted by fewer pairs than this (or than half of those that do not fit the
/// rotation alone) is no consensus: those pairs are then all rejected (e.g. a still camera with a
/// few bad tracks).
constexpr size_t kMinConsensus = 5;

}  // namespace

std::vector<int> EssentialRansac(const std::vector<Eigen::Vector3d>& f1, const std::vector<Eigen::Vector3d>& f2,
                                 const std::vector<int>& usable, double threshold, std::mt19937* rng) {
  if (usable.size() < 8) return usable;
  std::vector<int> best;
  std::vector<int> sample(8);
  int iterations = 200;  // lowered as the consensus grows: 99 % to draw one all-inlier sample
  for (int iter = 0; iter < iterations; ++iter) {
    for (int& s : sample) s = usable[std::uniform_int_distribution<size_t>(0, usable.size() - 1)(*rng)];
    const Eigen::Matrix3d E = EssentialFromBearings(f1, f2, sample);
    std::vector<int> inliers;
    for (int i : usable) {
      if (EpipolarError(E, f1[static_cast<size_t>(i)], f2[static_cast<size_t>(i)]) < threshold) inliers.push_back(i);
    }
    if (inliers.size() > best.size()) {
      best.swap(inliers);
      const double w = static_cast<double>(best.size()) / static_cast<double>(usable.size());
      const double all_inliers = std::pow(w, 8);
      if (all_inliers > 1.0 - 1e-9) break;
      const double needed = std::ceil(std::log(0.01) / std::log1p(-all_inliers)) + 1.0;
      if (needed < iterations) iterations = static_cast<int>(needed);
    }
  }
  if (best.size() >= 8) {  // refit on the consensus, final classification
    const Eigen::Matrix3d E = EssentialFromBearings(f1, f2, best);
    std::vector<int> refit;
    for (int i : usable) {
      if (EpipolarError(E, f1[static_cast<size_t>(i)], f2[static_cast<size_t>(i)]) < threshold) refit.push_back(i);
    }
    if (refit.size() >= best.size()) best.swap(refit);
  }
  std::sort(best.begin(), best.end());
  return best;
}

std::vector<int> TranslationRansac(const std::vector<Eigen::Vector3d>& g, const std::vector<Eigen::Vector3d>& f2,
                                   const std::vector<int>& usable, double threshold, std::mt19937* rng) {
  std::vector<Eigen::Vector3d> m(g.size());
  std::vector<int> rotation_only, moving;
  for (int i : usable) {
    const size_t k = static_cast<size_t>(i);
    m[k] = g[k].cross(f2[k]);
    (m[k].norm() < threshold ? rotation_only : moving).push_back(i);
  }
  const auto consensus = [&](const Eigen::Vector3d& t) {
    std::vector<int> in;
    for (int i : moving) {
      const size_t k = static_cast<size_t>(i);
      if (KnownRotationError(t, g[k], f2[k], m[k]) < threshold) in.push_back(i);
    }
    return in;
  };
  std::vector<int> best;
  if (moving.size() >= 2) {
    int iterations = 100;  // lowered as the consensus grows: 99 % to draw one all-inlier pair
    for (int iter = 0; iter < iterations; ++iter) {
      const size_t i = static_cast<size_t>(moving[std::uniform_int_distribution<size_t>(0, moving.size() - 1)(*rng)]);
      const size_t j = static_cast<size_t>(moving[std::uniform_int_distribution<size_t>(0, moving.size() - 1)(*rng)]);
      const Eigen::Vector3d t = m[i].cross(m[j]);
      if (i == j || !(t.norm() > 1e-12)) continue;
      std::vector<int> in = consensus(t.normalized());
      if (in.size() > best.size()) {
        best.swap(in);
        const double w = static_cast<double>(best.size()) / static_cast<double>(moving.size());
        if (w > 1.0 - 1e-9) break;
        const double needed = std::ceil(std::log(0.01) / std::log1p(-w * w)) + 1.0;
        if (needed < iterations) iterations = static_cast<int>(needed);
      }
    }
    // Two pairs always agree with their own t: a consensus must be a majority of the moving pairs.
    if (best.size() < std::max(kMinConsensus, (moving.size() + 1) / 2)) best.clear();
    if (!best.empty()) {  // refit: t . m = 0 in least squares over the consensus
      Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
      for (int i : best) A += m[static_cast<size_t>(i)].normalized() * m[static_cast<size_t>(i)].normalized().transpose();
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(A);
      std::vector<int> refit = consensus(eig.eigenvectors().col(0));
      if (refit.size() >= best.size()) best.swap(refit);
    }
  }
  best.insert(best.end(), rotation_only.begin(), rotation_only.end());
  std::sort(best.begin(), best.end());
  return best;
}

}  // namespace clic::visual
