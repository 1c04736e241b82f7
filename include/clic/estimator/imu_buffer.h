#pragma once
/// The estimator's IMU input: checks each sample (finite, stamped, within the sensor's full scale,
/// newer than the last; a gap reported and counted), drops and counts those it refuses, and keeps
/// the others, in time order, until their window.
#include <cstdint>
#include <deque>

#include "clic/common/log.h"
#include "clic/common/types.h"
#include "clic/estimator/options.h"
#include "clic/estimator/timing.h"

namespace clic::estimator {

class ImuBuffer {
 public:
  /// max_gap_s: health.max_imu_gap_s.
  ImuBuffer(const ImuOptions& options, double max_gap_s, Logger log)
      : o_(options), max_gap_s_(max_gap_s), log_(std::move(log)) {}

  /// Keeps a sample that passes the checks (true); a gap before it is counted in timing.
  bool Add(const ImuSample& s, Timing* timing);
  /// The kept samples, oldest first (the estimator takes and drops them).
  std::deque<ImuSample>& Samples() { return samples_; }
  const std::deque<ImuSample>& Samples() const { return samples_; }
  /// Samples refused: not finite, unstamped, saturated, or not newer than the previous one.
  int64_t Dropped() const { return dropped_; }

 private:
  ImuOptions o_;
  double max_gap_s_;
  Logger log_;
  std::deque<ImuSample> samples_;
  int64_t dropped_ = 0;
};

}  // namespace clic::estimator
