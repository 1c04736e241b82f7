#pragma once
/// RANSAC of the two-view epipolar geometry on unit bearings (the tracker's outlier test).
/// Errors are angles (as sines): a pixel threshold divided by the camera's pixels per radian.
#include <Eigen/Core>
#include <random>
#include <vector>

namespace clic::visual {

/// The pairs (f1[i], f2[i]), i in `usable`, consistent with one essential matrix (8-point
/// samples, then a refit on the consensus): f2^T E f1 = 0 within `threshold` of either ray's
/// epipolar plane. Returns the inlier indices, ascending.
std::vector<int> EssentialRansac(const std::vector<Eigen::Vector3d>& f1, const std::vector<Eigen::Vector3d>& f2,
                                 const std::vector<int>& usable, double threshold, std::mt19937* rng);

/// With the rotation known (g[i] = R_cur_prev f1[i], the previous ray in the current frame): the
/// pairs consistent with one translation direction t, f2 . (t x g) = 0 (two-point samples, then a
/// least-squares refit). A pair within `threshold` of the rotation alone (a far point, or a camera
/// that does not move) fits every translation and is always an inlier: the essential matrix's
/// eight-point fit over a baseline of centimetres often misses the rotation by more than the
/// threshold and so rejects exactly those far points. Returns the inlier indices, ascending.
std::vector<int> TranslationRansac(const std::vector<Eigen::Vector3d>& g, const std::vector<Eigen::Vector3d>& f2,
                                   const std::vector<int>& usable, double threshold, std::mt19937* rng);

}  // namespace clic::visual
