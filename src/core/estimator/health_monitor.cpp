#include "clic/estimator/health_monitor.h"

#include <limits>
#include <sstream>

#include "clic/common/time.h"

namespace clic::estimator {

HealthMonitor::HealthMonitor(const HealthOptions& options, size_t num_lidars, int64_t window_ns, Logger logger)
    : o_(options), window_ns_(window_ns), log_(std::move(logger)), lidar_silent_since_(num_lidars, -1) {}

void HealthMonitor::Diverge(int64_t t_ns, const std::string& cause, const std::string& what) {
  divergence_ = Divergence{t_ns, cause, what};
  log_.LogOnce(LogLevel::kWarn, "diverged-" + cause, "diverged in the window ending at " + std::to_string(NsToSec(t_ns)) +
               " s: " + what + "; nothing of it is published and the run starts over (reported once per cause; "
               "timing.json lists every reset)");
}

void HealthMonitor::ReportSilentSensors(const WindowReport& r, Timing* timing) {
  // The sensors that were silent in this window (the estimator let it go on without them).
  const auto silent = [&](const std::string& key, const std::string& name, const std::string& others, int64_t last_ns,
                          int64_t* since, int64_t* count) {
    if (last_ns < r.end_ns) {
      ++*count;
      if (*since >= 0) return;
      *since = r.begin_ns;
      log_.LogOnce(LogLevel::kWarn, key + "-silent",
                   name + (last_ns == std::numeric_limits<int64_t>::min() ? " has delivered nothing"
                                                                          : " silent after " + std::to_string(NsToSec(last_ns)) + " s") +
                       ": the windows go on without it, with " + others +
                       " (at most health.max_imu_only_s with the IMU alone); its silent windows are counted in "
                       "timing.json (reported once)");
    } else if (*since >= 0) {
      log_.LogOnce(LogLevel::kInfo, key + "-back", name + " delivers again after " +
                   std::to_string(NsToSec(r.begin_ns - *since)) + " s of silence: its data is used again (reported once)");
      *since = -1;
    }
  };
  const size_t num_lidars = r.lidar_last_ns.size();
  const std::string lidar_others =
      r.camera_last_ns ? "the camera and the IMU" : num_lidars > 1 ? "the other LiDAR and the IMU" : "the IMU alone";
  for (size_t i = 0; i < num_lidars; ++i) {
    silent("lidar-" + std::to_string(i), "LiDAR " + std::to_string(i), lidar_others, r.lidar_last_ns[i],
           &lidar_silent_since_[i], &timing->lidar_silent_windows);
  }
  if (r.camera_last_ns) {
    silent("camera", "camera", num_lidars > 1 ? "the LiDARs and the IMU" : "the LiDAR and the IMU", *r.camera_last_ns,
           &camera_silent_since_, &timing->camera_silent_windows);
  }
}

bool HealthMonitor::TrackAssociation(const WindowReport& r) {
  if (r.map_empty || static_cast<int>(r.num_points) < o_.min_points) return false;
  const double ratio = static_cast<double>(r.num_associated) / static_cast<double>(r.num_points);
  if (usual_association_ < 0.0) usual_association_ = ratio;
  const bool bad_association = ratio < o_.min_association_ratio && ratio < o_.association_drop * usual_association_;
  bad_association_s_ = bad_association ? bad_association_s_ + NsToSec(window_ns_) : 0.0;
  // The usual fraction follows the windows that are not bad (an average over about a second).
  if (!bad_association) usual_association_ += std::min(1.0, NsToSec(window_ns_)) * (ratio - usual_association_);
  return bad_association;
}

void HealthMonitor::Check(const WindowReport& r, Timing* timing) {
  ReportSilentSensors(r, timing);
  // Divergence.
  const auto& h = o_;
  if (r.exteroceptive) last_extero_ns_ = r.end_ns;
  const WindowState& s = r.state;
  std::ostringstream what;
  std::string cause;
  failed_solves_ = r.solver_failed ? failed_solves_ + 1 : 0;
  if (r.solver_failed) {
    log_.LogOnce(LogLevel::kWarn, "solver-failed", "the solve of the window ending at " + std::to_string(NsToSec(r.end_ns)) +
                 " s failed (" + r.solver_message + "): the window keeps its initial values; " +
                 std::to_string(kMaxFailedSolves) + " in a row are a divergence (reported once)");
  }
  const bool bad_association = TrackAssociation(r);
  if (!r.finite_state || !s.gyro_bias.allFinite() || !s.accel_bias.allFinite()) {
    cause = "nonfinite";
    what << "a NaN or infinite state";
  } else if (s.v_w.norm() > h.max_velocity) {
    cause = "velocity";
    what << "speed " << s.v_w.norm() << " m/s beyond health.max_velocity = " << h.max_velocity;
  } else if (s.gyro_bias.norm() > h.max_gyro_bias || s.accel_bias.norm() > h.max_accel_bias) {
    cause = "bias";
    what << "biases " << s.gyro_bias.norm() << " rad/s, " << s.accel_bias.norm() << " m/s^2 beyond health.max_gyro_bias = "
         << h.max_gyro_bias << " / max_accel_bias = " << h.max_accel_bias;
  } else if (failed_solves_ >= kMaxFailedSolves) {
    cause = "solver";
    what << "the solve failed in " << failed_solves_ << " windows in a row (" << r.solver_message << ")";
  } else if (bad_association_s_ >= h.max_bad_association_s - 1e-9) {
    cause = "association";
    what << "for " << bad_association_s_ << " s fewer than health.min_association_ratio = " << h.min_association_ratio
         << " of the LiDAR points found a plane in the local map (" << r.num_associated << " of " << r.num_points
         << " in the last window, against " << usual_association_ * 100.0 << " % before): the map alignment is lost";
  } else if (r.end_ns - last_extero_ns_ > SecToNs(h.max_imu_only_s)) {
    cause = "imu-only";
    what << "no LiDAR point or image for " << NsToSec(r.end_ns - last_extero_ns_)
         << " s (health.max_imu_only_s = " << h.max_imu_only_s << "): the IMU alone is not trusted longer";
  }
  if (!cause.empty()) return Diverge(r.end_ns, cause, what.str());
  if (bad_association) return;  // not diverged yet, not healthy either
  healthy_ = s;
}

}  // namespace clic::estimator
