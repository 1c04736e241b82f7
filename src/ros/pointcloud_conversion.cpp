#include "clic/ros/pointcloud_conversion.h"

#include <sensor_msgs/PointField.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <vector>

#include "clic/common/assert.h"
#include "clic/common/time.h"
#include "clic/ros/time_conversions.h"

namespace clic::ros_shell {
namespace {

using sensor_msgs::PointField;

constexpr const char* kTimeCandidates[] = {"t", "time", "timestamp", "offset_time", "time_offset", "ts"};
/// Relative per-point times of one scan span about this much (s); used to pick the unit.
constexpr double kMinScanSpreadS = 0.02;
constexpr double kMaxScanSpreadS = 0.5;
/// Values above this many seconds are absolute (Unix epoch) times, not offsets within a scan.
constexpr double kEpochThresholdS = 1e8;

struct Failure {
  std::string cause;  ///< LogOnce key suffix
  std::string message;
};

/// Where a used field sits in this cloud's points.
struct FieldRef {
  bool present = false;
  std::string name;
  uint32_t offset = 0;
  uint8_t type = 0;
};

struct CloudLayout {
  FieldRef x, y, z, intensity, ring, time;
  uint64_t width = 0, height = 0, point_step = 0, row_step = 0;
  bool organized = false;
};

size_t TypeSize(uint8_t type) {
  switch (type) {
    case PointField::INT8: case PointField::UINT8: return 1;
    case PointField::INT16: case PointField::UINT16: return 2;
    case PointField::INT32: case PointField::UINT32: case PointField::FLOAT32: return 4;
    case PointField::FLOAT64: return 8;
    default: return 0;
  }
}
bool IsFloat(uint8_t type) { return type == PointField::FLOAT32 || type == PointField::FLOAT64; }
bool IsInteger(uint8_t type) { return TypeSize(type) > 0 && !IsFloat(type); }

/// Unaligned, typed load (little-endian host; big-endian clouds are rejected).
template <typename T>
T Load(const uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

int64_t ReadInteger(const uint8_t* p, uint8_t type) {
  switch (type) {
    case PointField::INT8: return Load<int8_t>(p);
    case PointField::UINT8: return Load<uint8_t>(p);
    case PointField::INT16: return Load<int16_t>(p);
    case PointField::UINT16: return Load<uint16_t>(p);
    case PointField::INT32: return Load<int32_t>(p);
    case PointField::UINT32: return Load<uint32_t>(p);
    default: return 0;
  }
}

double ReadNumber(const uint8_t* p, uint8_t type) {
  if (type == PointField::FLOAT32) return Load<float>(p);
  if (type == PointField::FLOAT64) return Load<double>(p);
  return static_cast<double>(ReadInteger(p, type));
}

/// Nanoseconds in one unit, or 0 for an unknown unit name.
double UnitToNs(const std::string& unit) {
  if (unit == "s") return 1e9;
  if (unit == "ms") return 1e6;
  if (unit == "us") return 1e3;
  if (unit == "ns") return 1.0;
  return 0.0;
}

const char* UnitName(double to_ns) {
  if (to_ns == 1e9) return "s";
  if (to_ns == 1e6) return "ms";
  if (to_ns == 1e3) return "us";
  if (to_ns == 1.0) return "ns";
  return "?";
}

/// value * to_ns rounded to int64 without losing the fraction of large values (Unix seconds in a
/// double keep ~0.2 us; splitting off the whole part keeps all of it). False if not representable.
bool FloatToNs(double value, double to_ns, int64_t* ns) {
  if (!std::isfinite(value)) return false;
  const double whole = std::floor(value);
  if (std::abs(whole) * to_ns > 4e18) return false;
  const double frac = value - whole;  // exact, in [0, 1)
  *ns = static_cast<int64_t>(whole) * std::llround(to_ns) + std::llround(frac * to_ns);
  return true;
}

std::string FieldList(const sensor_msgs::PointCloud2& msg) {
  std::string names;
  for (const PointField& f : msg.fields) names += (names.empty() ? "" : " ") + f.name;
  return names.empty() ? "none" : names;
}

const PointField* FindField(const sensor_msgs::PointCloud2& msg, const std::string& name) {
  for (const PointField& f : msg.fields) {
    if (f.name == name) return &f;
  }
  return nullptr;
}

FieldRef RefOf(const PointField& f) { return FieldRef{true, f.name, f.offset, f.datatype}; }

/// Sizes, row_step and every field's extent against point_step. Uses 64-bit products throughout.
bool CheckSizes(const sensor_msgs::PointCloud2& msg, const std::string& who, CloudLayout* l, Failure* fail) {
  std::ostringstream os;
  os << who;
  l->width = msg.width;
  l->height = msg.height;
  l->point_step = msg.point_step;
  l->row_step = msg.row_step;
  l->organized = msg.height > 1;
  if (l->width * l->height == 0) {
    os << "empty cloud (width " << msg.width << " x height " << msg.height << ")";
    *fail = {"empty", os.str()};
    return false;
  }
  if (msg.is_bigendian) {
    *fail = {"big-endian", who + "cloud is big-endian; big-endian is not supported"};
    return false;
  }
  if (l->point_step == 0) {
    *fail = {"point-step", who + "point_step is 0"};
    return false;
  }
  const uint64_t row_bytes = l->width * l->point_step;
  if (msg.data.size() < row_bytes * l->height) {
    os << "cloud data has " << msg.data.size() << " bytes, fewer than width " << l->width << " x height "
       << l->height << " x point_step " << l->point_step << " = " << row_bytes * l->height << " (truncated)";
    *fail = {"truncated", os.str()};
    return false;
  }
  if (l->height > 1 && (l->row_step < row_bytes || (l->height - 1) * l->row_step + row_bytes > msg.data.size())) {
    os << "row_step " << l->row_step << " is inconsistent with width " << l->width << " x point_step "
       << l->point_step << " = " << row_bytes << ", height " << l->height << " and " << msg.data.size()
       << " data bytes (rows would overlap or read beyond the data)";
    *fail = {"row-step", os.str()};
    return false;
  }
  for (const PointField& f : msg.fields) {
    const uint64_t end = f.offset + static_cast<uint64_t>(TypeSize(f.datatype)) * std::max<uint32_t>(f.count, 1);
    if (TypeSize(f.datatype) > 0 && end > l->point_step) {
      os << "field '" << f.name << "' (" << PointFieldTypeName(f.datatype) << " x" << f.count << " at offset "
         << f.offset << ") ends at byte " << end << ", beyond point_step " << l->point_step;
      *fail = {"field-beyond-point-step", os.str()};
      return false;
    }
  }
  return true;
}

/// x, y, z (float32/float64) and the optional intensity and ring.
bool ResolveGeometry(const sensor_msgs::PointCloud2& msg, const std::string& who, const Logger& log,
                     const std::string& key, CloudLayout* l, Failure* fail) {
  FieldRef* xyz[3] = {&l->x, &l->y, &l->z};
  const char* names[3] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k) {
    const PointField* f = FindField(msg, names[k]);
    if (f == nullptr) {
      *fail = {"no-xyz", who + "cloud has no '" + names[k] + "' field (fields: " + FieldList(msg) + ")"};
      return false;
    }
    if (!IsFloat(f->datatype)) {
      *fail = {"xyz-type", who + "field '" + names[k] + "' has type " + PointFieldTypeName(f->datatype) +
                               "; x, y, z must be float32 or float64"};
      return false;
    }
    *xyz[k] = RefOf(*f);
  }
  if (const PointField* f = FindField(msg, "intensity")) {
    if (TypeSize(f->datatype) > 0) {
      l->intensity = RefOf(*f);
    } else {
      log.LogOnce(LogLevel::kWarn, key + "intensity-type",
                  who + "field 'intensity' has type " + PointFieldTypeName(f->datatype) + "; intensities set to 0");
    }
  }
  if (const PointField* f = FindField(msg, "ring")) {
    if (IsInteger(f->datatype)) {
      l->ring = RefOf(*f);
    } else {
      log.LogOnce(LogLevel::kWarn, key + "ring-type",
                  who + "field 'ring' has type " + PointFieldTypeName(f->datatype) +
                      " (not an integer); using the row index (organized) or 0 as the ring");
    }
  }
  return true;
}

/// The per-point time field: the one found in earlier clouds, the forced one, or the first candidate.
bool ResolveTime(const sensor_msgs::PointCloud2& msg, const std::string& who, const std::optional<TimeField>& known,
                 const std::string& forced, CloudLayout* l, Failure* fail) {
  if (known) {
    const PointField* f = FindField(msg, known->name);
    if (f == nullptr) {
      *fail = {"time-field-gone", who + "cloud has no field '" + known->name +
                                      "' (the per-point time of earlier clouds; fields: " + FieldList(msg) + ")"};
      return false;
    }
    if (f->datatype != known->datatype) {
      *fail = {"time-field-type-changed", who + "time field '" + known->name + "' changed type from " +
                                              PointFieldTypeName(known->datatype) + " to " +
                                              PointFieldTypeName(f->datatype) + " since the first cloud"};
      return false;
    }
    l->time = RefOf(*f);
    return true;
  }
  if (!forced.empty()) {
    const PointField* f = FindField(msg, forced);
    if (f == nullptr || TypeSize(f->datatype) == 0) {
      *fail = {"no-time-field", who + "cloud has no numeric per-point time field '" + forced +
                                    "' (set by time_field; fields: " + FieldList(msg) + ")"};
      return false;
    }
    l->time = RefOf(*f);
    return true;
  }
  for (const char* name : kTimeCandidates) {
    const PointField* f = FindField(msg, name);
    if (f != nullptr && TypeSize(f->datatype) > 0) {
      l->time = RefOf(*f);
      return true;
    }
  }
  std::string expected;
  for (const char* name : kTimeCandidates) expected += (expected.empty() ? "" : ", ") + std::string(name);
  *fail = {"no-time-field",
           who + "cloud has no per-point time field (fields: " + FieldList(msg) + "); expected one of " + expected};
  return false;
}

/// A kept point before its time is known: the raw time value (integer or float).
struct RawPoints {
  std::vector<LidarPoint> points;  ///< t_ns unset
  std::vector<int64_t> raw_int;
  std::vector<double> raw_float;
  double min = std::numeric_limits<double>::infinity();
  double max = -std::numeric_limits<double>::infinity();
  uint64_t total = 0;
};

/// Pass 1: geometry, intensity, ring, organized column and raw time of every usable point.
void ReadPoints(const sensor_msgs::PointCloud2& msg, const CloudLayout& l, RawPoints* raw, PointCloudStats* stats) {
  const uint64_t n = l.width * l.height;
  const bool float_time = IsFloat(l.time.type);
  raw->total = n;
  raw->points.reserve(n);
  if (float_time) {
    raw->raw_float.reserve(n);
  } else {
    raw->raw_int.reserve(n);
  }
  for (uint64_t i = 0; i < n; ++i) {
    const uint64_t row = i / l.width, col = i % l.width;
    const uint8_t* p = msg.data.data() + (l.organized ? row * l.row_step : 0) + col * l.point_step;
    LidarPoint pt;
    pt.p = Eigen::Vector3f(static_cast<float>(ReadNumber(p + l.x.offset, l.x.type)),
                           static_cast<float>(ReadNumber(p + l.y.offset, l.y.type)),
                           static_cast<float>(ReadNumber(p + l.z.offset, l.z.type)));
    if (!pt.p.allFinite()) {
      ++stats->dropped_non_finite;
      continue;
    }
    if (pt.p.x() == 0.0f && pt.p.y() == 0.0f && pt.p.z() == 0.0f) {
      ++stats->dropped_zero;
      continue;
    }
    const double t = ReadNumber(p + l.time.offset, l.time.type);
    if (!std::isfinite(t)) {
      ++stats->dropped_bad_time;
      continue;
    }
    const int64_t ring = l.ring.present ? ReadInteger(p + l.ring.offset, l.ring.type)
                                        : static_cast<int64_t>(l.organized ? row : 0);
    if (ring < 0 || ring > std::numeric_limits<uint16_t>::max()) {
      ++stats->dropped_bad_ring;
      continue;
    }
    pt.ring = static_cast<uint16_t>(ring);
    pt.column = static_cast<uint32_t>(col);
    if (l.intensity.present) pt.intensity = static_cast<float>(ReadNumber(p + l.intensity.offset, l.intensity.type));
    raw->points.push_back(pt);
    if (float_time) {
      raw->raw_float.push_back(t);
    } else {
      raw->raw_int.push_back(static_cast<int64_t>(t));  // exact: integer fields are <= 32 bits
    }
    raw->min = std::min(raw->min, t);
    raw->max = std::max(raw->max, t);
  }
}

/// The unit whose spread best matches one scan (log-distance to [kMinScanSpreadS, kMaxScanSpreadS]).
double UnitFromSpread(double spread) {
  double best = 1.0, best_distance = std::numeric_limits<double>::infinity();
  for (const double to_ns : {1e9, 1e6, 1e3, 1.0}) {
    const double s = spread * to_ns * 1e-9;
    const double d = s < kMinScanSpreadS ? std::log(kMinScanSpreadS / s)
                                         : (s > kMaxScanSpreadS ? std::log(s / kMaxScanSpreadS) : 0.0);
    if (d < best_distance) {
      best_distance = d;
      best = to_ns;
    }
  }
  return best;
}

/// Unit and absolute/relative from the field's datatype and the first cloud's values.
bool DetectTime(const FieldRef& f, const RawPoints& raw, const PointCloudOptions& o, const std::string& who,
                const Logger& log, const std::string& key, TimeField* time, Failure* fail) {
  time->name = f.name;
  time->datatype = f.type;
  time->offset = f.offset;
  const double spread = raw.max - raw.min;
  if (!o.time_unit.empty()) {
    time->to_ns = UnitToNs(o.time_unit);
  } else if (spread > 0.0) {
    time->to_ns = UnitFromSpread(spread);
  } else {
    time->to_ns = IsFloat(f.type) ? 1e9 : 1.0;
    log.LogOnce(LogLevel::kWarn, key + "time-unit-guess",
                who + "all points of the first cloud share one time; cannot detect the unit of '" + f.name +
                    "', assuming " + UnitName(time->to_ns) + " (set time_unit to be sure)");
  }
  const double min_s = raw.min * time->to_ns * 1e-9, max_s = raw.max * time->to_ns * 1e-9;
  time->absolute = IsFloat(f.type) && min_s > kEpochThresholdS;
  if (time->absolute && f.type == PointField::FLOAT32) {
    std::ostringstream os;
    os << who << "field '" << f.name << "' holds absolute times (" << min_s << " s) as float32, which resolves only "
       << std::ldexp(1.0, std::ilogb(min_s) - 23) << " s at that magnitude; cannot use it";
    *fail = {"float32-absolute-time", os.str()};
    return false;
  }
  if (!time->absolute && (min_s < -1e-3 || max_s > 1.5 * o.scan_period_s)) {
    std::ostringstream os;
    os << who << "per-point times in '" << f.name << "' span [" << min_s << ", " << max_s
       << "] s after the scan start; expected within [0, " << o.scan_period_s
       << "] (check the stamp convention, scan_period_s and time_unit)";
    log.LogOnce(LogLevel::kWarn, key + "time-range", os.str());
  }
  return true;
}

/// Pass 2: absolute times (base + relative, or the absolute value); drops values that do not fit.
void AssignTimes(const TimeField& time, int64_t base_ns, RawPoints* raw, PointCloudStats* stats) {
  const bool float_time = IsFloat(time.datatype);
  const int64_t to_ns_int = std::llround(time.to_ns);
  size_t kept = 0;
  for (size_t i = 0; i < raw->points.size(); ++i) {
    int64_t r_ns = 0;
    if (float_time) {
      if (!FloatToNs(raw->raw_float[i], time.to_ns, &r_ns)) {
        ++stats->dropped_bad_time;
        continue;
      }
    } else {
      r_ns = raw->raw_int[i] * to_ns_int;  // |raw| < 2^32, to_ns <= 1e9: fits
    }
    raw->points[kept] = raw->points[i];
    raw->points[kept].t_ns = base_ns + r_ns;
    ++kept;
  }
  raw->points.resize(kept);
}

/// Unorganized columns (order within the ring), rings, start and end.
void FinishScan(const CloudLayout& l, int lidar, std::vector<LidarPoint>* points, LidarScan* scan) {
  int max_ring = 0;
  for (const LidarPoint& p : *points) max_ring = std::max<int>(max_ring, p.ring);
  if (!l.organized) {
    std::vector<uint32_t> next(static_cast<size_t>(max_ring) + 1, 0);
    for (LidarPoint& p : *points) p.column = next[p.ring]++;
  }
  scan->lidar = lidar;
  scan->rings = l.organized ? std::max<int>(static_cast<int>(l.height), max_ring + 1) : max_ring + 1;
  scan->start_ns = std::numeric_limits<int64_t>::max();
  scan->end_ns = std::numeric_limits<int64_t>::min();
  for (const LidarPoint& p : *points) {
    scan->start_ns = std::min(scan->start_ns, p.t_ns);
    scan->end_ns = std::max(scan->end_ns, p.t_ns);
  }
  scan->points.swap(*points);
}

std::string DropSummary(uint64_t total, const PointCloudStats& before, const PointCloudStats& after) {
  std::ostringstream os;
  os << "all " << total << " points dropped (non-finite " << after.dropped_non_finite - before.dropped_non_finite
     << ", zero " << after.dropped_zero - before.dropped_zero << ", bad time "
     << after.dropped_bad_time - before.dropped_bad_time << ", bad ring "
     << after.dropped_bad_ring - before.dropped_bad_ring << ")";
  return os.str();
}

}  // namespace

std::string PointFieldTypeName(uint8_t datatype) {
  switch (datatype) {
    case PointField::INT8: return "int8";
    case PointField::UINT8: return "uint8";
    case PointField::INT16: return "int16";
    case PointField::UINT16: return "uint16";
    case PointField::INT32: return "int32";
    case PointField::UINT32: return "uint32";
    case PointField::FLOAT32: return "float32";
    case PointField::FLOAT64: return "float64";
    default: return "unknown(" + std::to_string(datatype) + ")";
  }
}

std::string TimeField::Describe() const {
  return "'" + name + "' (" + PointFieldTypeName(datatype) + ", " + UnitName(to_ns) + ", " +
         (absolute ? "absolute" : "relative to the scan start") + ")";
}

PointCloudConverter::PointCloudConverter(const PointCloudOptions& options, clic::Logger logger)
    : options_(options), logger_(std::move(logger)) {}

bool PointCloudConverter::Reject(const std::string& cause, const std::string& message, std::string* error) {
  ++stats_.clouds_rejected;
  if (error != nullptr) *error = message;
  logger_.LogOnce(LogLevel::kWarn, "pointcloud/lidar" + std::to_string(options_.lidar_index) + "/" + cause,
                  message + "; skipping such clouds (logged once)");
  return false;
}

bool PointCloudConverter::Convert(const sensor_msgs::PointCloud2& msg, clic::LidarScan* scan, std::string* error) {
  CLIC_ASSERT(scan != nullptr, "Convert needs an output scan");
  const std::string who = "lidar " + std::to_string(options_.lidar_index) + ": ";
  const std::string key = "pointcloud/lidar" + std::to_string(options_.lidar_index) + "/";
  if (!options_.time_unit.empty() && UnitToNs(options_.time_unit) == 0.0) {
    return Reject("time-unit-option", who + "time_unit '" + options_.time_unit + "' is not one of s, ms, us, ns", error);
  }
  CloudLayout layout;
  Failure fail;
  if (!CheckSizes(msg, who, &layout, &fail) || !ResolveGeometry(msg, who, logger_, key, &layout, &fail) ||
      !ResolveTime(msg, who, time_, options_.time_field, &layout, &fail)) {
    return Reject(fail.cause, fail.message, error);
  }
  const PointCloudStats before = stats_;
  RawPoints raw;
  ReadPoints(msg, layout, &raw, &stats_);
  if (raw.points.empty()) return Reject("all-dropped", who + DropSummary(raw.total, before, stats_), error);

  TimeField time;
  if (time_) {
    time = *time_;
  } else if (!DetectTime(layout.time, raw, options_, who, logger_, key, &time, &fail)) {
    return Reject(fail.cause, fail.message, error);
  }
  int64_t base_ns = 0;
  if (!time.absolute) {
    base_ns = ToNs(msg.header.stamp);
    if (base_ns == 0) return Reject("zero-stamp", who + "header stamp is zero (per-point times are relative)", error);
    if (options_.stamp == StampConvention::kScanEnd) {
      if (!(options_.scan_period_s > 0.0 && options_.scan_period_s < 10.0)) {
        return Reject("scan-period", who + "scan_period_s must be in (0, 10) s with the stamp at the scan end", error);
      }
      base_ns -= SecToNs(options_.scan_period_s);
    }
  }
  AssignTimes(time, base_ns, &raw, &stats_);
  if (raw.points.empty()) return Reject("all-dropped", who + DropSummary(raw.total, before, stats_), error);

  if (!time_) {
    time_ = time;
    std::string how = options_.stamp == StampConvention::kScanEnd
                          ? "; header stamp = scan end, period " + std::to_string(options_.scan_period_s) + " s"
                          : "; header stamp = scan start";
    if (time.absolute) how = "";
    logger_.Info(who, "per-point time from field ", time.Describe(), how,
                 options_.time_unit.empty() ? "" : " (unit from time_unit)",
                 options_.time_field.empty() ? "" : " (field from time_field)");
  }
  ++stats_.clouds_converted;
  stats_.points_kept += raw.points.size();
  FinishScan(layout, options_.lidar_index, &raw.points, scan);
  return true;
}

bool ConvertImu(const sensor_msgs::Imu& msg, clic::ImuSample* out, std::string* error) {
  CLIC_ASSERT(out != nullptr, "ConvertImu needs an output sample");
  const int64_t t_ns = ToNs(msg.header.stamp);
  const Eigen::Vector3d gyro(msg.angular_velocity.x, msg.angular_velocity.y, msg.angular_velocity.z);
  const Eigen::Vector3d accel(msg.linear_acceleration.x, msg.linear_acceleration.y, msg.linear_acceleration.z);
  std::string problem;
  if (t_ns == 0) problem = "imu: header stamp is zero";
  else if (!gyro.allFinite()) problem = "imu: non-finite angular_velocity";
  else if (!accel.allFinite()) problem = "imu: non-finite linear_acceleration";
  if (!problem.empty()) {
    if (error != nullptr) *error = problem;
    return false;
  }
  out->t_ns = t_ns;
  out->gyro = gyro;
  out->accel = accel;
  return true;
}

}  // namespace clic::ros_shell
