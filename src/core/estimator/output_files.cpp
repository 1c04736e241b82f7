#include "clic/estimator/output_files.h"

#include <fstream>
#include <iomanip>

namespace clic::estimator {

TrajectoryWriter::TrajectoryWriter(const std::string& path) : path_(path) { Open(); }

void TrajectoryWriter::Open() {
  file_ = std::fopen(path_.c_str(), "w");
  if (file_) std::fprintf(file_, "# timestamp tx ty tz qx qy qz qw  (IMU frame in the world frame, z up)\n");
  count_ = 0;
}

bool TrajectoryWriter::MoveTo(const std::string& path) {
  if (std::rename(path_.c_str(), path.c_str()) != 0) return false;
  path_ = path;
  return true;
}

TrajectoryWriter::~TrajectoryWriter() {
  if (file_) std::fclose(file_);
}

void TrajectoryWriter::Comment(const std::string& text) {
  if (!file_) return;
  std::fprintf(file_, "# %s\n", text.c_str());
  std::fflush(file_);
}

void TrajectoryWriter::Write(const std::vector<spline::TimedPose>& poses) {
  if (!file_ || poses.empty()) return;
  for (const spline::TimedPose& p : poses) {
    const int64_t sec = p.t_ns / kNsPerSec, nsec = p.t_ns % kNsPerSec;
    std::fprintf(file_, "%ld.%09ld %.6f %.6f %.6f %.9f %.9f %.9f %.9f\n", static_cast<long>(sec), static_cast<long>(nsec),
                 p.p_w_b.x(), p.p_w_b.y(), p.p_w_b.z(), p.q_w_b.x(), p.q_w_b.y(), p.q_w_b.z(), p.q_w_b.w());
  }
  std::fflush(file_);
  count_ += poses.size();
}

namespace {

/// Where the LiDAR left a direction unconstrained: the windows, the smallest ratio and the spans
/// (t of begin and end, the weakest direction in the world frame, the smallest information ratio).
void WriteDegeneracy(std::ostream& out, const Timing& timing) {
  out << "  \"degenerate_windows\": " << timing.degenerate_windows << ",\n";
  out << "  \"min_translation_ratio\": " << timing.min_translation_ratio << ",\n";
  out << "  \"degenerate_spans\": [";
  for (size_t i = 0; i < timing.degenerate_spans.size(); ++i) {
    const Timing::DegenerateSpan& d = timing.degenerate_spans[i];
    out << (i ? ", " : "") << "{\"begin\": " << NsToSec(d.begin_ns) << ", \"end\": " << NsToSec(d.end_ns)
        << ", \"axis\": [" << d.axis.x() << ", " << d.axis.y() << ", " << d.axis.z() << "], \"min_ratio\": " << d.min_ratio
        << "}";
  }
  out << "],\n";
}

}  // namespace

bool WriteTiming(const std::string& path, const Timing& timing, double wall_s, double data_s) {
  std::ofstream out(path);
  if (!out) return false;
  auto stage = [&](const char* name) {
    const auto it = timing.stage_s.find(name);
    return it == timing.stage_s.end() ? 0.0 : it->second;
  };
  const bool visual = timing.images > 0;
  // A front end on its own thread is not part of the estimator thread's wall time.
  const double named = stage("local_map") + stage("trajectory_update") + stage("prior_update") +
                       (timing.frontend_thread ? 0.0 : stage("visual_frontend")) + stage("visual_update");
  out << std::setprecision(6) << std::fixed;
  out << "{\n  \"stages\": {\n";
  out << "    \"local_map\": " << stage("local_map") << ",\n";
  out << "    \"trajectory_update\": " << stage("trajectory_update") << ",\n";
  out << "    \"prior_update\": " << stage("prior_update") << ",\n";
  if (visual) {
    out << "    \"visual_frontend\": " << stage("visual_frontend") << ",\n";
    out << "    \"visual_update\": " << stage("visual_update") << ",\n";
  }
  out << "    \"others\": " << std::max(0.0, wall_s - named) << "\n  },\n";
  out << "  \"total\": " << wall_s << ",\n";
  out << "  \"data_duration\": " << data_s << ",\n";
  out << "  \"real_time_factor\": " << (data_s > 0 ? wall_s / data_s : 0.0) << ",\n";
  out << "  \"windows\": " << timing.windows << ",\n";
  out << "  \"failed_solves\": " << timing.failed_solves << ",\n";
  // imu.adaptive_noise: the IMU factors' sigmas over the white noise (mean over the windows, largest)
  const double windows = std::max(1, timing.windows);
  out << "  \"imu_noise_scale\": {\"gyro_mean\": " << timing.imu_gyro_scale_sum / windows
      << ", \"gyro_max\": " << timing.imu_gyro_scale_max << ", \"accel_mean\": " << timing.imu_accel_scale_sum / windows
      << ", \"accel_max\": " << timing.imu_accel_scale_max << "},\n";
  out << "  \"lidar_factors\": " << timing.lidar_factors << ",\n";
  out << "  \"imu_factors\": " << timing.imu_factors << ",\n";
  out << "  \"still_windows\": " << timing.still_windows << ",\n";
  if (timing.loop_candidates > 0) {
    out << "  \"loops\": {\"closed\": " << timing.loops.size() << ", \"candidates\": " << timing.loop_candidates
        << ", \"refused\": " << timing.loop_refusals << ", \"within_noise\": " << timing.loop_within_noise << "},\n";
  }
  if (timing.restart_data_s) {
    // estimator.time_offset_rerun: the run started again at this data time; the stages include the
    // first run's time, "windows" and the counts are the second's
    out << "  \"time_offset_restart\": {\"data_s\": " << *timing.restart_data_s
        << ", \"first_run_windows\": " << timing.first_run_windows << "},\n";
  }
  if (visual) {
    out << "  \"images\": " << timing.images << ",\n";
    // true: visual_frontend ran on its own thread, beside the others (not part of "total")
    out << "  \"visual_frontend_thread\": " << (timing.frontend_thread ? "true" : "false") << ",\n";
    out << "  \"visual_factors\": " << timing.visual_factors << ",\n";
    out << "  \"landmarks_triangulated\": " << timing.landmarks_triangulated << ",\n";
    out << "  \"landmarks_lidar_depth\": " << timing.landmarks_lidar_depth << ",\n";
    out << "  \"landmarks_persistent\": " << timing.landmarks_persistent << ",\n";
    out << "  \"persistent_observations\": " << timing.persistent_observations << ",\n";
    out << "  \"visual_outliers\": " << timing.visual_outliers << ",\n";
    out << "  \"visual_unprojectable\": " << timing.visual_unprojectable << ",\n";  // of the outliers
  }
  // Faults met (README "Faults, divergence and resets") and every time the run started over.
  out << "  \"faults\": {\"imu_gaps\": " << timing.imu_gaps << ", \"lidar_silent_windows\": " << timing.lidar_silent_windows
      << ", \"camera_silent_windows\": " << timing.camera_silent_windows
      << ", \"clock_skew_drops\": " << timing.clock_skew_drops << "},\n";
  out << "  \"dynamic\": {\"held_back\": " << timing.dynamic_held_back << ", \"removed\": " << timing.dynamic_removed
      << ", \"window_points\": " << timing.dynamic_window_points << "},\n";
  WriteDegeneracy(out, timing);
  out << "  \"resets\": [";
  for (size_t i = 0; i < timing.resets.size(); ++i) {
    const Timing::Reset& r = timing.resets[i];
    out << (i ? ", " : "") << "{\"t\": " << NsToSec(r.t_ns) << ", \"cause\": \"" << r.cause
        << "\", \"seeded\": " << (r.seeded ? "true" : "false") << "}";
  }
  out << "],\n";
  out << "  \"solves\": " << timing.solves << ",\n";
  out << "  \"solver_iterations\": " << timing.solver_iterations << ",\n";
  out << "  \"unconverged_solves\": " << timing.unconverged << "\n}\n";
  return static_cast<bool>(out);
}

bool WriteTimeOffsets(const std::string& path, const Timing& timing) {
  std::ofstream out(path);
  if (!out) return false;
  out << "# t_s,t_imu_s,t_camera_s,estimated  (after each window: its end on the LiDAR clock, t_I, t_C, and 1 once "
         "they are estimated)\n"
      << std::setprecision(9) << std::fixed;
  for (const Timing::TimeOffsets& o : timing.time_offsets) {
    out << NsToSec(o.t_ns) << "," << o.imu << "," << o.camera << "," << (o.estimated ? 1 : 0) << "\n";
  }
  return static_cast<bool>(out);
}

}  // namespace clic::estimator

namespace clic::estimator {

bool WriteLoops(const std::string& path, const Timing& timing) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) return false;
  std::fprintf(f, "# t_s,current_s,match_s,current_x,current_y,current_z,match_x,match_y,match_z,icp_rms_m,"
                  "inlier_ratio,correction_m,correction_rad,icp_s,graph_s,spline_s,apply_s,wall_s,windows_meanwhile\n");
  for (const Timing::Loop& l : timing.loops) {
    std::fprintf(f, "%.9f,%.9f,%.9f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.5f,%.4f,%.4f,%.5f,%.4f,%.4f,%.4f,%.4f,%.4f,%d\n",
                 NsToSec(l.t_ns), NsToSec(l.current_ns), NsToSec(l.match_ns), l.p_current.x(), l.p_current.y(), l.p_current.z(),
                 l.p_match.x(), l.p_match.y(), l.p_match.z(), l.rms, l.inlier_ratio, l.correction_m, l.correction_rad,
                 l.icp_s, l.graph_s, l.spline_s, l.apply_s, l.wall_s, l.windows_meanwhile);
  }
  return std::fclose(f) == 0;
}

}  // namespace clic::estimator
