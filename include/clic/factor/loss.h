#pragma once
/// Robust losses for the LiDAR and visual residuals, chosen in the config.
#include <ceres/loss_function.h>

#include <string>

#include "clic/common/option_table.h"

namespace clic::factor {

/// A robust loss (config: a subsection, e.g. estimator.lidar_loss.type, .scale).
#define CLIC_LOSS_OPTIONS(X)                                                                        \
  X(opt, std::string, type, "huber", "", (OneOf(x, "huber", "cauchy", "none")), "the robust loss")   \
  X(opt, double, scale, 1.0, "sigmas", x > 0, "where the loss stops being quadratic, in units of the whitened residual")

struct LossOptions {
  CLIC_LOSS_OPTIONS(CLIC_OPTION_MEMBER)
  CLIC_OPTION_VISITOR(CLIC_LOSS_OPTIONS)
};

/// A new loss (the caller, usually ceres::Problem, takes ownership), nullptr for "none".
/// Returns false with *error on an unknown type or a non-positive scale.
bool MakeLoss(const LossOptions& options, ceres::LossFunction** loss, std::string* error);

}  // namespace clic::factor
