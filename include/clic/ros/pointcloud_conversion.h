#pragma once
/// sensor_msgs/PointCloud2 and Imu -> the core's LidarScan and ImuSample.
/// Clouds are parsed by field name and datatype (never through a fixed point struct), so the
/// Ouster OS1, Velodyne XYZIRT, Livox and Hesai layouts all read through the same path. Every
/// read is bounds-checked against the message's own sizes and done with memcpy (fields may be
/// unaligned, e.g. Velodyne's packed 22-byte points).
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/PointCloud2.h>

#include <cstdint>
#include <optional>
#include <string>

#include "clic/common/log.h"
#include "clic/common/types.h"

namespace clic::ros_shell {

/// What the header stamp of a cloud marks.
enum class StampConvention {
  kScanStart,  ///< the first column (Newer College, LVI-SAM)
  kScanEnd,    ///< the end of the scan (NTU VIRAL): the scan covers [stamp - period, stamp]
};

struct PointCloudOptions {
  /// Index of the LiDAR in the config; copied into LidarScan::lidar and prefixed to messages.
  int lidar_index = 0;
  /// What the header stamp marks (only used for relative per-point times).
  StampConvention stamp = StampConvention::kScanStart;
  /// Scan period (s); with kScanEnd the scan covers [stamp - period, stamp].
  double scan_period_s = 0.1;
  /// Per-point time field: "" = detect from t, time, timestamp, offset_time, time_offset, ts.
  std::string time_field;
  /// Unit of the per-point time field: "" = detect from the first cloud; else s, ms, us or ns.
  std::string time_unit;
};

/// How a topic's clouds carry per-point time, detected once from the first usable cloud.
struct TimeField {
  std::string name;
  uint8_t datatype = 0;  ///< sensor_msgs::PointField datatype
  uint32_t offset = 0;   ///< byte offset within a point (in the first cloud)
  double to_ns = 1.0;    ///< nanoseconds per unit of the field (1, 1e3, 1e6 or 1e9)
  /// true: values are absolute times on the header's clock (Unix epoch); false: relative to the
  /// scan start.
  bool absolute = false;
  /// e.g. "'t' (uint32, ns, relative to the scan start)".
  std::string Describe() const;
};

/// Counts since construction.
struct PointCloudStats {
  uint64_t clouds_converted = 0;
  uint64_t clouds_rejected = 0;
  uint64_t points_kept = 0;
  uint64_t dropped_non_finite = 0;  ///< NaN or inf in x, y or z
  uint64_t dropped_zero = 0;        ///< x = y = z = 0 (the Ouster driver's no-return)
  uint64_t dropped_bad_time = 0;    ///< non-finite (or out of range) per-point time
  uint64_t dropped_bad_ring = 0;    ///< ring value negative or above 65535
};

class PointCloudConverter {
 public:
  PointCloudConverter(const PointCloudOptions& options, clic::Logger logger);

  /// Converts one cloud into a LidarScan with absolute per-point times (ns, the header's clock).
  /// Returns false and sets *error (and logs once per cause through the logger) when the cloud
  /// cannot be used; never reads out of bounds. *scan is written only on success.
  bool Convert(const sensor_msgs::PointCloud2& msg, clic::LidarScan* scan, std::string* error);

  /// The detected time field (valid after the first successful Convert).
  const std::optional<TimeField>& Time() const { return time_; }

  const PointCloudStats& Stats() const { return stats_; }
  const PointCloudOptions& Options() const { return options_; }

 private:
  /// Counts the rejection, sets *error and logs `message` once per `cause`.
  bool Reject(const std::string& cause, const std::string& message, std::string* error);

  PointCloudOptions options_;
  clic::Logger logger_;
  std::optional<TimeField> time_;
  PointCloudStats stats_;
};

/// Imu -> ImuSample (t = header stamp). Returns false with *error for a zero stamp or non-finite
/// values. The orientation (if any) is not used.
bool ConvertImu(const sensor_msgs::Imu& msg, clic::ImuSample* out, std::string* error);

/// "uint32", "float32", ... ("unknown(9)" for an invalid datatype).
std::string PointFieldTypeName(uint8_t datatype);

}  // namespace clic::ros_shell
