#pragma once
/// The output contract of every run (README "Evaluation and benchmarks"): trajectory.tum written
/// incrementally and flushed, timing.json with the per-stage seconds.
#include <cstdio>
#include <string>
#include <vector>

#include "clic/estimator/estimator.h"

namespace clic::estimator {

/// TUM lines "t x y z qx qy qz qw" (t in seconds of the measurements' clock), flushed per call.
class TrajectoryWriter {
 public:
  explicit TrajectoryWriter(const std::string& path);
  ~TrajectoryWriter();
  TrajectoryWriter(const TrajectoryWriter&) = delete;
  TrajectoryWriter& operator=(const TrajectoryWriter&) = delete;
  bool Ok() const { return file_ != nullptr; }
  void Write(const std::vector<spline::TimedPose>& poses);
  /// A "# text" line (a reset; TUM readers such as evo skip it), flushed.
  void Comment(const std::string& text);
  /// Moves the file (still open) to path, replacing what is there; false if it cannot.
  bool MoveTo(const std::string& path);
  size_t Count() const { return count_; }

 private:
  void Open();
  std::string path_;
  std::FILE* file_ = nullptr;
  size_t count_ = 0;
};

/// timing.json: {"stages": {...}, "total", "data_duration", "real_time_factor", "windows", ...}.
/// "others" is the wall time not in the named stages (reading, conversion, features, output).
bool WriteTiming(const std::string& path, const Timing& timing, double wall_s, double data_s);
/// time_offsets.csv: after each window, its end (s, LiDAR clock), the estimates of t_I and t_C (s)
/// and whether they were estimated in it (1) or still held at their start values (0).
bool WriteTimeOffsets(const std::string& path, const Timing& timing);
/// loops.csv: every loop closed (loop.enable): when (s, window end), the two keyscans' times and
/// corrected positions, the ICP fitness, the correction and the time each stage took.
bool WriteLoops(const std::string& path, const Timing& timing);

}  // namespace clic::estimator
