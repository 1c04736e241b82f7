#pragma once
/// Robust losses for the LiDAR and visual residuals, chosen in the config.
#include <ceres/loss_function.h>

#include <string>

namespace clic::factor {

struct LossOptions {
  /// "huber", "cauchy" or "none".
  std::string type = "huber";
  /// Scale of the loss in units of the (whitened) residual: where it stops being quadratic.
  double scale = 1.0;
};

/// A new loss (the caller, usually ceres::Problem, takes ownership), nullptr for "none".
/// Returns false with *error on an unknown type or a non-positive scale.
bool MakeLoss(const LossOptions& options, ceres::LossFunction** loss, std::string* error);

}  // namespace clic::factor
