#include "clic/factor/loss.h"

namespace clic::factor {

bool MakeLoss(const LossOptions& options, ceres::LossFunction** loss, std::string* error) {
  *loss = nullptr;
  if (options.type == "none") return true;
  if (!(options.scale > 0.0)) {
    *error = "loss scale must be positive (got " + std::to_string(options.scale) + ")";
    return false;
  }
  if (options.type == "huber") {
    *loss = new ceres::HuberLoss(options.scale);
  } else if (options.type == "cauchy") {
    *loss = new ceres::CauchyLoss(options.scale);
  } else {
    *error = "unknown loss '" + options.type + "' (expected huber, cauchy or none)";
    return false;
  }
  return true;
}

}  // namespace clic::factor
