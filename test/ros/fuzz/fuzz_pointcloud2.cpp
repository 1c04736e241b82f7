// libFuzzer target: sensor_msgs/PointCloud2 -> LidarScan (PointCloudConverter::Convert) under several
// option sets, one converter for up to three clouds (so the detected time field is reused), with the
// invariants of a correct conversion checked by CLIC_ASSERT (an abort the fuzzer reports). Built by
// scripts/fuzz (clang, libFuzzer, ASan, UBSan) and, with replay_main.cpp, as the CTest replay
// fuzz_pointcloud2_replay (gcc).
//
// Input: an options byte (DecodeOptions), a cloud count, then per cloud a mode byte and either
//  - a raw cloud (DecodeRaw): stamp, sizes, flags, fields (names from kNames or raw strings, offsets,
//    datatypes including invalid ones, counts) and a data blob whose length is its own, not
//    width x height x point_step (so truncated and oversized data both occur); or
//  - a well-formed cloud of one sensor layout (Layouts(): Ouster, Velodyne, Hesai, RoboSense, Livox,
//    float64) with rows, columns, stamp, time unit and invalid points from the input, then a list of
//    corruptions (Corrupt: bytes, sizes, fields, data length, stamp).
// Reads past the end of the input yield zeros, so every input decodes.
#include <sensor_msgs/PointCloud2.h>
#include <sensor_msgs/PointField.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "clic/common/assert.h"
#include "clic/common/log.h"
#include "clic/common/time.h"
#include "clic/common/types.h"
#include "clic/ros/pointcloud_conversion.h"
#include "clic/ros/time_conversions.h"
#include "fuzz_input.h"

#if !CLIC_ASSERTS_ENABLED
#error "the fuzz targets check their invariants with CLIC_ASSERT: build them with CLIC_ENABLE_ASSERTS"
#endif

namespace clic::fuzz {


namespace {

using ros_shell::PointCloudConverter;
using ros_shell::PointCloudOptions;
using ros_shell::PointCloudStats;
using ros_shell::StampConvention;
using ros_shell::TimeField;
using sensor_msgs::PointField;

constexpr int64_t kStampNs = 1600000000123456789LL;  ///< a Unix-like header stamp
/// Caps what one cloud allocates (the sizes in the header are not capped: they need not match).
constexpr uint32_t kMaxDataBytes = 1u << 16;
/// Field names: the layouts' own, the time candidates, near misses and an empty one.
constexpr const char* kNames[] = {"x", "y", "z", "intensity", "t", "time", "timestamp", "ring", "offset_time",
                                  "time_offset", "ts", "reflectivity", "noise", "range", "ambient", "tag", "line",
                                  "stamp_offset", "", "X", "t ", "rings"};
constexpr size_t kNumNames = sizeof(kNames) / sizeof(kNames[0]);
static_assert(kNumNames < 0x80, "DecodeName indexes the table with 7 bits");
/// A float time of this magnitude (ns) or less is kept, one above kDroppedNs dropped; in between either
/// is right (the converter's limit is 4e18 ns on the whole part).
constexpr long double kKeptNs = 3.9e18L, kDroppedNs = 4.1e18L;
/// |t_ns - t| for float time fields: rounding to the ns plus the error of t itself.
constexpr long double kFloatTimeToleranceNs = 2.0L;


/// The inverse of ByteReader, for the seeds.
class ByteWriter {
 public:
  ByteWriter& U8(uint8_t v) {
    bytes.push_back(v);
    return *this;
  }
  ByteWriter& U16(uint16_t v) { return Raw(v); }
  ByteWriter& U32(uint32_t v) { return Raw(v); }
  ByteWriter& F64(double v) { return Raw(v); }
  ByteWriter& Size(uint32_t v) {
    if (v < 0xE0) return U8(static_cast<uint8_t>(v));
    if (v <= 0xFFFF) return U8(0xE0).U16(static_cast<uint16_t>(v));
    return U8(0xFF).U32(v);
  }
  ByteWriter& Append(const std::vector<uint8_t>& b) {
    bytes.insert(bytes.end(), b.begin(), b.end());
    return *this;
  }
  std::vector<uint8_t> bytes;

 private:
  template <typename T>
  ByteWriter& Raw(T v) {
    uint8_t b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    bytes.insert(bytes.end(), b, b + sizeof(T));
    return *this;
  }
};

class NullSink : public LogSink {
 public:
  void Write(LogLevel, std::string_view) override {}
};

// ------------------------------------------------------------------------------- typed access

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

template <typename T>
double LoadAs(const uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return static_cast<double>(v);
}

/// The value of a field of a valid datatype (every integer type fits a double exactly).
double ReadNumber(const uint8_t* p, uint8_t type) {
  switch (type) {
    case PointField::INT8: return LoadAs<int8_t>(p);
    case PointField::UINT8: return LoadAs<uint8_t>(p);
    case PointField::INT16: return LoadAs<int16_t>(p);
    case PointField::UINT16: return LoadAs<uint16_t>(p);
    case PointField::INT32: return LoadAs<int32_t>(p);
    case PointField::UINT32: return LoadAs<uint32_t>(p);
    case PointField::FLOAT32: return LoadAs<float>(p);
    case PointField::FLOAT64: return LoadAs<double>(p);
    default: return 0.0;
  }
}

template <typename T>
void StoreAs(uint8_t* p, double v) {
  T t;
  if constexpr (std::is_floating_point_v<T>) {
    t = static_cast<T>(v);
  } else {  // rounded and clamped: an out-of-range float-to-integer conversion is UB
    const double lo = static_cast<double>(std::numeric_limits<T>::min());
    const double hi = static_cast<double>(std::numeric_limits<T>::max());
    t = std::isnan(v) ? T{0} : static_cast<T>(std::clamp(std::round(v), lo, hi));
  }
  std::memcpy(p, &t, sizeof(T));
}

/// Writes v at byte `at` as `type`; nothing if it does not fit in the data.
void Store(std::vector<uint8_t>* data, uint64_t at, uint8_t type, double v) {
  if (TypeSize(type) == 0 || at + TypeSize(type) > data->size()) return;
  uint8_t* p = data->data() + at;
  switch (type) {
    case PointField::INT8: StoreAs<int8_t>(p, v); break;
    case PointField::UINT8: StoreAs<uint8_t>(p, v); break;
    case PointField::INT16: StoreAs<int16_t>(p, v); break;
    case PointField::UINT16: StoreAs<uint16_t>(p, v); break;
    case PointField::INT32: StoreAs<int32_t>(p, v); break;
    case PointField::UINT32: StoreAs<uint32_t>(p, v); break;
    case PointField::FLOAT32: StoreAs<float>(p, v); break;
    case PointField::FLOAT64: StoreAs<double>(p, v); break;
  }
}

/// The first field of that name (the converter's rule too).
const PointField* FindField(const sensor_msgs::PointCloud2& msg, const std::string& name) {
  for (const PointField& f : msg.fields) {
    if (f.name == name) return &f;
  }
  return nullptr;
}

// ------------------------------------------------------------------------------- decoding

/// Options from one byte: bit 0 the stamp convention, bits 1-3 time_field, bits 4-6 time_unit (one of
/// them invalid), bit 7 a raw scan_period_s (any double: NaN, negative, huge) from the next 8 bytes.
PointCloudOptions DecodeOptions(ByteReader* in) {
  constexpr const char* kTimeFields[8] = {"", "", "", "t", "time", "timestamp", "stamp_offset", "ring"};
  constexpr const char* kTimeUnits[8] = {"", "", "", "s", "ms", "us", "ns", "sec"};
  const uint8_t b = in->U8();
  PointCloudOptions o;
  o.lidar_index = 1;
  o.stamp = (b & 1) ? StampConvention::kScanEnd : StampConvention::kScanStart;
  o.time_field = kTimeFields[(b >> 1) & 7];
  o.time_unit = kTimeUnits[(b >> 4) & 7];
  if (b & 0x80) o.scan_period_s = in->F64();
  return o;
}

/// A name from kNames (byte < 0x80) or a raw string of up to 15 bytes.
std::string DecodeName(ByteReader* in) {
  const uint8_t b = in->U8();
  if (b < 0x80) return kNames[b % kNumNames];
  const std::vector<uint8_t> raw = in->Bytes(b & 0x0F);
  return std::string(raw.begin(), raw.end());
}

/// A raw cloud; EncodeRaw writes the same layout.
sensor_msgs::PointCloud2 DecodeRaw(ByteReader* in) {
  sensor_msgs::PointCloud2 c;
  c.header.stamp.sec = in->U32();  // set directly: ros::Time's constructor would normalize nsec
  c.header.stamp.nsec = in->U32();
  c.height = in->Size();
  c.width = in->Size();
  c.point_step = in->Size();
  const uint8_t flags = in->U8();
  c.is_bigendian = flags & 1;
  c.is_dense = (flags & 2) != 0;
  // Bit 2: row_step = width x point_step + padding (wrapping like the 32-bit field); else as given.
  const uint32_t step = in->Size();
  c.row_step = (flags & 4) ? static_cast<uint32_t>(uint64_t{c.width} * c.point_step + step) : step;
  const int num_fields = in->U8() % 16;
  for (int k = 0; k < num_fields; ++k) {
    PointField f;
    f.name = DecodeName(in);
    f.offset = in->Size();
    const uint8_t type = in->U8();
    f.datatype = type < 0xE0 ? type % 10 : type;  // 0, 9 and 0xE0.. are invalid
    const uint8_t count = in->U8();
    f.count = count < 0xC0 ? 1 : (count < 0xFF ? count - 0xC0 : in->U32());
    c.fields.push_back(f);
  }
  const uint32_t length = std::min(in->Size(), kMaxDataBytes);
  c.data = in->Bytes(length);
  // Short of input: the rest of the blob repeats what there was (zeros if nothing).
  const size_t given = c.data.size();
  c.data.resize(length, 0);
  for (size_t i = given; given > 0 && i < length; ++i) c.data[i] = c.data[i % given];
  return c;
}

std::vector<uint8_t> EncodeRaw(const sensor_msgs::PointCloud2& c) {
  ByteWriter w;
  w.U32(c.header.stamp.sec).U32(c.header.stamp.nsec).Size(c.height).Size(c.width).Size(c.point_step);
  const uint64_t row_bytes = uint64_t{c.width} * c.point_step;
  const bool padded = c.row_step >= row_bytes;
  w.U8((c.is_bigendian ? 1 : 0) | (c.is_dense ? 2 : 0) | (padded ? 4 : 0));
  w.Size(padded ? static_cast<uint32_t>(c.row_step - row_bytes) : c.row_step);
  w.U8(static_cast<uint8_t>(c.fields.size()));
  for (const PointField& f : c.fields) {
    const auto* name = std::find_if(std::begin(kNames), std::end(kNames), [&](const char* n) { return f.name == n; });
    if (name != std::end(kNames)) {
      w.U8(static_cast<uint8_t>(name - std::begin(kNames)));
    } else {
      const size_t length = std::min<size_t>(f.name.size(), 0x0F);
      w.U8(static_cast<uint8_t>(0x80 | length)).Append(std::vector<uint8_t>(f.name.begin(), f.name.begin() + length));
    }
    w.Size(f.offset).U8(f.datatype);
    if (f.count == 1) {
      w.U8(0);
    } else if (f.count < 0x3F) {
      w.U8(static_cast<uint8_t>(0xC0 + f.count));
    } else {
      w.U8(0xFF).U32(f.count);
    }
  }
  w.Size(static_cast<uint32_t>(c.data.size())).Append(c.data);
  return w.bytes;
}

struct FieldSpec {
  const char* name;
  uint32_t offset;
  uint8_t type;
};

/// A sensor's cloud layout as its driver publishes it.
struct Layout {
  const char* name;
  std::vector<FieldSpec> fields;
  uint32_t point_step;
  bool organized;    ///< rows x columns (height = rows); else one row in firing order (column-major)
  const char* time;  ///< the per-point time field
  double per_s;      ///< units of the time field per second (1e9: ns)
  bool absolute;     ///< Unix time; else relative to the header stamp
};

const std::vector<Layout>& Layouts() {
  constexpr uint8_t U8 = PointField::UINT8, U16 = PointField::UINT16, U32 = PointField::UINT32;
  constexpr uint8_t F32 = PointField::FLOAT32, F64 = PointField::FLOAT64;
  static const std::vector<Layout> layouts = {
      {"ouster_os1",
       {{"x", 0, F32}, {"y", 4, F32}, {"z", 8, F32}, {"intensity", 16, F32}, {"t", 20, U32},
        {"reflectivity", 24, U16}, {"ring", 26, U8}, {"noise", 28, U16}, {"range", 32, U32}},
       48, true, "t", 1e9, false},
      {"ouster_ros",
       {{"x", 0, F32}, {"y", 4, F32}, {"z", 8, F32}, {"intensity", 16, F32}, {"t", 20, U32},
        {"reflectivity", 24, U16}, {"ring", 26, U16}, {"ambient", 28, U16}, {"range", 32, U32}},
       48, true, "t", 1e9, false},
      {"velodyne",  // packed 22 bytes: 'time' unaligned at 18
       {{"x", 0, F32}, {"y", 4, F32}, {"z", 8, F32}, {"intensity", 12, F32}, {"ring", 16, U16}, {"time", 18, F32}},
       22, false, "time", 1.0, false},
      {"hesai",
       {{"x", 0, F32}, {"y", 4, F32}, {"z", 8, F32}, {"intensity", 12, F32}, {"timestamp", 16, F64}, {"ring", 24, U16}},
       32, false, "timestamp", 1.0, true},
      {"robosense",
       {{"x", 0, F32}, {"y", 4, F32}, {"z", 8, F32}, {"intensity", 12, F32}, {"ring", 16, U16}, {"timestamp", 24, F64}},
       32, true, "timestamp", 1.0, true},
      {"livox_offset_time",  // unaligned uint32 at 13, no ring
       {{"x", 0, F32}, {"y", 4, F32}, {"z", 8, F32}, {"intensity", 12, U8}, {"offset_time", 13, U32}},
       17, false, "offset_time", 1e9, false},
      {"livox_ros_driver2",  // float64 Unix nanoseconds
       {{"x", 0, F32}, {"y", 4, F32}, {"z", 8, F32}, {"intensity", 12, F32}, {"tag", 16, U8}, {"line", 17, U8},
        {"timestamp", 18, F64}},
       26, false, "timestamp", 1e9, true},
      {"float64_xyz",
       {{"x", 0, F64}, {"y", 8, F64}, {"z", 16, F64}, {"intensity", 24, F64}, {"ts", 32, U32}},
       36, false, "ts", 1e6, false},
  };
  return layouts;
}

/// Header stamp: 0: zero; odd: kStampNs + a uint32 of ns; even: raw sec and nsec.
ros::Time DecodeStamp(ByteReader* in) {
  const uint8_t sel = in->U8();
  if (sel == 0) return ros::Time();
  if (sel & 1) return ros_shell::FromNs(kStampNs + in->U32());
  ros::Time t;
  t.sec = in->U32();
  t.nsec = in->U32();
  return t;
}

/// A well-formed cloud of one layout: rows x columns points over a 0.1 s sweep, some made invalid.
sensor_msgs::PointCloud2 BuildLayout(ByteReader* in) {
  const Layout& l = Layouts()[in->U8() % Layouts().size()];
  const uint32_t rows = 1 + in->U8() % 16, cols = 1 + in->U8() % 32;
  sensor_msgs::PointCloud2 c;
  c.header.stamp = DecodeStamp(in);
  c.header.frame_id = "lidar";
  constexpr double kPerS[5] = {0.0, 1.0, 1e3, 1e6, 1e9};  // 0: the layout's own unit
  const uint8_t unit = in->U8() % 5;
  const double per_s = unit == 0 ? l.per_s : kPerS[unit];
  const uint32_t invalid_every = in->U8() % 32;  // 0: none
  for (const FieldSpec& s : l.fields) {
    PointField f;
    f.name = s.name;
    f.offset = s.offset;
    f.datatype = s.type;
    f.count = 1;
    c.fields.push_back(f);
  }
  c.height = l.organized ? rows : 1;
  c.width = l.organized ? cols : rows * cols;
  c.point_step = l.point_step;
  c.row_step = c.width * c.point_step;
  c.is_bigendian = false;
  c.is_dense = invalid_every == 0;
  c.data.assign(static_cast<size_t>(c.row_step) * c.height, 0);
  const double stamp_s = NsToSec(ros_shell::ToNs(c.header.stamp));
  // What each field holds (looked up once, not per point).
  enum Role { kX, kY, kZ, kIntensity, kRing, kTime, kOther };
  std::vector<Role> roles;
  for (const PointField& f : c.fields) {
    const std::string& n = f.name;
    roles.push_back(n == "x" ? kX : n == "y" ? kY : n == "z" ? kZ : n == "intensity" ? kIntensity
                    : n == "ring" || n == "line" ? kRing : n == l.time ? kTime : kOther);
  }
  for (uint32_t r = 0; r < rows; ++r) {
    for (uint32_t col = 0; col < cols; ++col) {
      const uint64_t i = l.organized ? uint64_t{r} * cols + col : uint64_t{col} * rows + r;
      const double t_s = 0.1 * col / cols + 1e-6 * r;
      double x = 1.0 + 0.05 * col + 0.01 * r, y = r - 0.5 * rows, z = 0.5;
      double t = (l.absolute ? stamp_s + t_s : t_s) * per_s;
      if (invalid_every > 0 && i % invalid_every == invalid_every - 1) {
        switch ((i / invalid_every) % 4) {
          case 0: x = std::numeric_limits<double>::quiet_NaN(); break;
          case 1: x = y = z = 0.0; break;  // the Ouster driver's no-return
          case 2: t = std::numeric_limits<double>::quiet_NaN(); break;
          case 3: z = -std::numeric_limits<double>::infinity(); break;
        }
      }
      const double values[kOther + 1] = {x, y, z, 10.0 * r + col % 100, static_cast<double>(r), t,
                                         static_cast<double>(i % 200)};
      for (size_t k = 0; k < c.fields.size(); ++k) {
        Store(&c.data, i * c.point_step + c.fields[k].offset, c.fields[k].datatype, values[roles[k]]);
      }
    }
  }
  return c;
}

/// Applies a list of corruptions: data bytes, data length, sizes, fields, endianness, stamp.
void Corrupt(ByteReader* in, sensor_msgs::PointCloud2* c) {
  const int n = in->U8() % 16;
  for (int k = 0; k < n; ++k) {
    const uint8_t op = in->U8() % 16;
    const size_t nf = c->fields.size();
    PointField* f = nf > 0 && op >= 7 && op <= 12 ? &c->fields[in->U8() % nf] : nullptr;
    switch (op) {
      case 0: {  // one byte
        const uint32_t at = in->U32();
        const uint8_t v = in->U8();
        if (!c->data.empty()) c->data[at % c->data.size()] = v;
        break;
      }
      case 1: {  // four bytes, e.g. a float NaN or inf
        const uint32_t at = in->U32(), v = in->U32();
        if (c->data.size() >= 4) std::memcpy(c->data.data() + at % (c->data.size() - 3), &v, 4);
        break;
      }
      case 2: c->data.resize(std::min<uint64_t>(in->U32() % (2 * c->data.size() + 64), kMaxDataBytes)); break;
      case 3: c->width = in->Size(); break;
      case 4: c->height = in->Size(); break;
      case 5: c->point_step = in->Size(); break;
      case 6: c->row_step = in->Size(); break;
      case 7: if (f) f->offset = in->Size(); break;
      case 8: if (f) f->datatype = in->U8(); break;
      case 9: if (f) f->count = in->Size(); break;
      case 10: if (f) f->name = DecodeName(in); break;
      case 11: if (f) c->fields.erase(c->fields.begin() + (f - c->fields.data())); break;
      case 12:
        if (f) {
          PointField copy = *f;  // before push_back moves the fields
          copy.offset = in->Size();
          c->fields.push_back(copy);
        }
        break;
      case 13: c->is_bigendian = !c->is_bigendian; break;
      case 14: c->header.stamp = DecodeStamp(in); break;
      case 15:
        if (nf >= 2) {
          const size_t a = in->U8() % nf, b = in->U8() % nf;
          std::swap(c->fields[a], c->fields[b]);
        }
        break;
    }
  }
}

// ------------------------------------------------------------------------------- invariants

/// What Convert must leave as it was when it rejects a cloud.
LidarScan Untouched() {
  LidarScan s;
  s.lidar = -7;
  s.start_ns = 42;
  s.end_ns = 41;
  s.rings = -3;
  s.points.resize(1);
  s.points[0].t_ns = 5;
  return s;
}
bool IsUntouched(const LidarScan& s) {
  return s.lidar == -7 && s.start_ns == 42 && s.end_ns == 41 && s.rings == -3 && s.points.size() == 1 &&
         s.points[0].t_ns == 5;
}

bool SameTime(const std::optional<TimeField>& a, const std::optional<TimeField>& b) {
  if (!a || !b) return !a && !b;
  return a->name == b->name && a->datatype == b->datatype && a->offset == b->offset && a->to_ns == b->to_ns &&
         a->absolute == b->absolute;
}

bool SameFloat(float a, float b) { return a == b || (std::isnan(a) && std::isnan(b)); }

/// One point of the cloud as PointCloud2 defines it (point (row, col) at row x row_step + col x
/// point_step) and the converter documents it (which points are dropped, how times are made).
struct Expected {
  enum Kind { kDropped, kKept, kEither } kind = kDropped;
  LidarPoint point;  ///< t_ns unused; column set for organized clouds only
  long double t_ns = 0.0L;
  long double tolerance_ns = 0.0L;
};

/// The reference reading of an accepted cloud, independent of the converter's code.
class Reference {
 public:
  Reference(const sensor_msgs::PointCloud2& msg, const TimeField& time, const PointCloudOptions& o) : msg_(msg) {
    x_ = FindField(msg, "x");
    y_ = FindField(msg, "y");
    z_ = FindField(msg, "z");
    time_ = FindField(msg, time.name);
    CLIC_ASSERT(x_ && y_ && z_ && IsFloat(x_->datatype) && IsFloat(y_->datatype) && IsFloat(z_->datatype),
                "accepted a cloud without float x, y and z");
    CLIC_ASSERT(time_ != nullptr && time_->datatype == time.datatype, "accepted a cloud without its time field");
    ring_ = FindField(msg, "ring");
    if (ring_ && !IsInteger(ring_->datatype)) ring_ = nullptr;
    intensity_ = FindField(msg, "intensity");
    if (intensity_ && TypeSize(intensity_->datatype) == 0) intensity_ = nullptr;
    to_ns_ = time.to_ns;
    if (!time.absolute) {
      base_ns_ = ros_shell::ToNs(msg.header.stamp);
      if (o.stamp == StampConvention::kScanEnd) base_ns_ -= SecToNs(o.scan_period_s);
    }
  }

  Expected At(uint64_t i) const {
    const uint64_t row = i / msg_.width, col = i % msg_.width;
    const unsigned __int128 at = static_cast<unsigned __int128>(row) * msg_.row_step +
                                 static_cast<unsigned __int128>(col) * msg_.point_step;
    Expected e;
    LidarPoint& p = e.point;
    p.p = Eigen::Vector3f(static_cast<float>(Read(at, x_)), static_cast<float>(Read(at, y_)),
                          static_cast<float>(Read(at, z_)));
    const double t = Read(at, time_);
    const double ring = ring_ ? Read(at, ring_) : static_cast<double>(msg_.height > 1 ? row : 0);
    if (!p.p.allFinite() || (p.p.x() == 0.0f && p.p.y() == 0.0f && p.p.z() == 0.0f) || !std::isfinite(t) ||
        ring < 0.0 || ring > 65535.0) {
      return e;  // kDropped
    }
    p.ring = static_cast<uint16_t>(ring);
    p.column = static_cast<uint32_t>(col);
    p.intensity = intensity_ ? static_cast<float>(Read(at, intensity_)) : 0.0f;
    const long double r_ns = static_cast<long double>(t) * to_ns_;
    e.t_ns = base_ns_ + r_ns;
    if (IsFloat(time_->datatype)) {
      e.tolerance_ns = kFloatTimeToleranceNs;
      e.kind = std::abs(r_ns) <= kKeptNs    ? Expected::kKept
               : std::abs(r_ns) > kDroppedNs ? Expected::kDropped
                                             : Expected::kEither;
    } else {
      e.kind = Expected::kKept;  // integer times (<= 32 bits) always convert, exactly
    }
    return e;
  }

 private:
  double Read(unsigned __int128 at, const PointField* f) const {
    const unsigned __int128 end = at + f->offset + TypeSize(f->datatype);
    CLIC_ASSERT(end <= msg_.data.size(), "accepted a cloud with a point beyond its data");
    return ReadNumber(msg_.data.data() + static_cast<size_t>(at) + f->offset, f->datatype);
  }

  const sensor_msgs::PointCloud2& msg_;
  const PointField *x_, *y_, *z_, *time_, *ring_, *intensity_;
  double to_ns_ = 1.0;
  int64_t base_ns_ = 0;
};

bool Matches(const LidarPoint& got, const Expected& e, bool organized) {
  return got.p == e.point.p && got.ring == e.point.ring && SameFloat(got.intensity, e.point.intensity) &&
         (!organized || got.column == e.point.column) &&
         std::abs(static_cast<long double>(got.t_ns) - e.t_ns) <= e.tolerance_ns;
}

/// The scan's points are exactly the cloud's valid points, in order, with the right values.
void CheckAgainstReference(const sensor_msgs::PointCloud2& msg, const LidarScan& scan, const TimeField& time,
                           const PointCloudOptions& o) {
  const Reference ref(msg, time, o);
  const uint64_t n = uint64_t{msg.width} * msg.height;
  size_t k = 0;
  for (uint64_t i = 0; i < n; ++i) {
    const Expected e = ref.At(i);
    if (e.kind == Expected::kDropped) continue;
    if (k < scan.points.size() && Matches(scan.points[k], e, msg.height > 1)) {
      ++k;
      continue;
    }
    CLIC_ASSERT(e.kind == Expected::kEither, "a valid point of the cloud is missing from the scan or differs");
  }
  CLIC_ASSERT(k == scan.points.size(), "the scan holds points that are not the cloud's");
}

/// The scan's own consistency: finite points, times within [start, end], rings and columns.
void CheckScan(const sensor_msgs::PointCloud2& msg, const LidarScan& scan, const PointCloudOptions& o) {
  const uint64_t n = uint64_t{msg.width} * msg.height;
  CLIC_ASSERT(scan.lidar == o.lidar_index, "the scan's lidar index is not the option's");
  CLIC_ASSERT(!scan.points.empty() && scan.points.size() <= n, "point count not in [1, width x height]");
  CLIC_ASSERT(scan.start_ns <= scan.end_ns, "scan start after its end");
  int64_t first = std::numeric_limits<int64_t>::max(), last = std::numeric_limits<int64_t>::min();
  int max_ring = 0;
  for (const LidarPoint& p : scan.points) max_ring = std::max<int>(max_ring, p.ring);
  std::vector<uint32_t> next_column(static_cast<size_t>(max_ring) + 1, 0);
  for (const LidarPoint& p : scan.points) {
    CLIC_ASSERT(p.p.allFinite(), "a non-finite point");
    CLIC_ASSERT(!(p.p.x() == 0.0f && p.p.y() == 0.0f && p.p.z() == 0.0f), "a zero point (no return) kept");
    CLIC_ASSERT(p.t_ns >= scan.start_ns && p.t_ns <= scan.end_ns, "a point time outside [start_ns, end_ns]");
    CLIC_ASSERT(p.ring < scan.rings, "a ring index not below the scan's ring count");
    if (msg.height > 1) {
      CLIC_ASSERT(p.column < msg.width, "an organized column beyond the width");
    } else {
      CLIC_ASSERT(p.column == next_column[p.ring]++, "an unorganized column is not the order within its ring");
    }
    first = std::min(first, p.t_ns);
    last = std::max(last, p.t_ns);
  }
  CLIC_ASSERT(first == scan.start_ns && last == scan.end_ns, "start_ns/end_ns are not the first/last point time");
  const int rings = msg.height > 1 ? std::max<int>(static_cast<int>(msg.height), max_ring + 1) : max_ring + 1;
  CLIC_ASSERT(scan.rings == rings, "ring count is neither the height nor the largest ring + 1");
}

void CheckTimeField(const TimeField& t, const PointCloudOptions& o) {
  CLIC_ASSERT(t.to_ns == 1.0 || t.to_ns == 1e3 || t.to_ns == 1e6 || t.to_ns == 1e9, "time unit not s, ms, us or ns");
  CLIC_ASSERT(!t.absolute || t.datatype == PointField::FLOAT64, "absolute times accepted from a non-float64 field");
  CLIC_ASSERT(o.time_field.empty() || t.name == o.time_field, "the time field is not the one set by time_field");
  const double forced = o.time_unit == "s" ? 1e9 : o.time_unit == "ms" ? 1e6 : o.time_unit == "us" ? 1e3 : 1.0;
  CLIC_ASSERT(o.time_unit.empty() || t.to_ns == forced, "the time unit is not the one set by time_unit");
  CLIC_ASSERT(!t.Describe().empty(), "an empty time field description");
}

void CheckStats(const PointCloudStats& a, const PointCloudStats& b, bool ok, uint64_t points, uint64_t kept) {
  CLIC_ASSERT(b.clouds_converted == a.clouds_converted + (ok ? 1 : 0), "clouds_converted not counted");
  CLIC_ASSERT(b.clouds_rejected == a.clouds_rejected + (ok ? 0 : 1), "clouds_rejected not counted");
  if (!ok) return;
  const uint64_t dropped = (b.dropped_non_finite - a.dropped_non_finite) + (b.dropped_zero - a.dropped_zero) +
                           (b.dropped_bad_time - a.dropped_bad_time) + (b.dropped_bad_ring - a.dropped_bad_ring);
  CLIC_ASSERT(b.points_kept == a.points_kept + kept, "points_kept not counted");
  CLIC_ASSERT(dropped + kept == points, "kept + dropped points is not width x height");
}

/// Converts one cloud and checks every invariant; with_error false passes a null error pointer.
void ConvertAndCheck(PointCloudConverter* conv, const sensor_msgs::PointCloud2& msg, bool with_error) {
  const PointCloudStats before = conv->Stats();
  const std::optional<TimeField> time_before = conv->Time();
  LidarScan scan = Untouched();
  std::string error;
  const bool ok = conv->Convert(msg, &scan, with_error ? &error : nullptr);
  CheckStats(before, conv->Stats(), ok, uint64_t{msg.width} * msg.height, ok ? scan.points.size() : 0);
  if (time_before) CLIC_ASSERT(SameTime(time_before, conv->Time()), "the detected time field changed");
  if (!ok) {
    CLIC_ASSERT(!with_error || !error.empty(), "a rejection without an error message");
    CLIC_ASSERT(IsUntouched(scan), "a rejected cloud wrote the output scan");
    CLIC_ASSERT(time_before || !conv->Time(), "a rejected cloud set the time field");
    return;
  }
  CLIC_ASSERT(conv->Time().has_value(), "no time field after a successful conversion");
  CheckTimeField(*conv->Time(), conv->Options());
  CheckScan(msg, scan, conv->Options());
  CheckAgainstReference(msg, scan, *conv->Time(), conv->Options());
}

// ------------------------------------------------------------------------------- seeds

/// A template cloud's bytes: layout, rows, columns, stamp kStampNs + 17 ns, unit, invalid points,
/// then the corruption list `ops` (count first).
std::vector<uint8_t> Template(uint8_t layout, uint8_t rows, uint8_t cols, uint8_t unit = 0, uint8_t invalid = 0,
                              const std::vector<uint8_t>& ops = {0}) {
  ByteWriter w;
  w.U8(1).U8(layout).U8(rows - 1).U8(cols - 1).U8(1).U32(17).U8(unit).U8(invalid).Append(ops);
  return w.bytes;
}

/// A template cloud, built and written as a raw cloud (mode 0).
std::vector<uint8_t> RawOf(const std::vector<uint8_t>& template_bytes) {
  ByteReader in(template_bytes.data() + 1, template_bytes.size() - 1);  // past the mode byte
  std::vector<uint8_t> raw = {0};
  const std::vector<uint8_t> cloud = EncodeRaw(BuildLayout(&in));
  raw.insert(raw.end(), cloud.begin(), cloud.end());
  return raw;
}

std::vector<uint8_t> Input(const std::vector<uint8_t>& options, const std::vector<std::vector<uint8_t>>& clouds) {
  ByteWriter w;
  w.Append(options).U8(static_cast<uint8_t>(clouds.size() - 1));
  for (const auto& c : clouds) w.Append(c);
  return w.bytes;
}

}  // namespace

std::vector<Seed> FuzzSeeds() {
  enum : uint8_t { kOuster, kOusterRos, kVelodyne, kHesai, kRoboSense, kLivox, kLivox2, kFloat64 };
  std::vector<Seed> seeds;
  for (size_t l = 0; l < Layouts().size(); ++l) {
    seeds.push_back({std::string("layout_") + Layouts()[l].name, Input({0}, {Template(l, 4, 32)})});
  }
  seeds.push_back({"ouster_scan_end_16x32", Input({1}, {Template(kOuster, 16, 32)})});
  seeds.push_back({"velodyne_invalid_points", Input({0}, {Template(kVelodyne, 16, 20, 0, 5)})});
  seeds.push_back({"velodyne_time_in_ms", Input({0}, {Template(kVelodyne, 16, 20, 2)})});
  seeds.push_back({"hesai_time_field_option", Input({5 << 1}, {Template(kHesai, 8, 16)})});
  seeds.push_back({"float64_time_unit_us", Input({5 << 4}, {Template(kFloat64, 2, 32)})});
  seeds.push_back({"livox_bad_time_unit", Input({7 << 4}, {Template(kLivox, 1, 32)})});
  seeds.push_back({"ring_as_time_field", Input({7 << 1}, {Template(kOusterRos, 4, 8)})});
  ByteWriter nan_period;
  nan_period.U8(0x81).F64(std::numeric_limits<double>::quiet_NaN());
  seeds.push_back({"scan_period_nan", Input(nan_period.bytes, {Template(kOuster, 2, 8)})});
  // Corruptions (op, operands...; see Corrupt), after the count byte.
  const std::vector<uint8_t> truncate = ByteWriter().U8(1).U8(2).U32(1000).bytes;  // data.resize(1000)
  seeds.push_back({"ouster_truncated", Input({0}, {Template(kOuster, 4, 8, 0, 0, truncate)})});
  seeds.push_back({"ouster_row_step", Input({0}, {Template(kOuster, 4, 8, 0, 0, {1, 6, 200})})});
  seeds.push_back({"ouster_width", Input({0}, {Template(kOuster, 4, 8, 0, 0, {1, 3, 9})})});
  seeds.push_back({"ouster_point_step", Input({0}, {Template(kOuster, 4, 8, 0, 0, {1, 5, 36})})});
  seeds.push_back({"ouster_field_offset", Input({0}, {Template(kOuster, 4, 8, 0, 0, {1, 7, 4, 46})})});
  seeds.push_back({"ouster_duplicate_x", Input({0}, {Template(kOuster, 4, 8, 0, 0, {1, 12, 0, 32})})});
  seeds.push_back({"velodyne_big_endian", Input({0}, {Template(kVelodyne, 4, 8, 0, 0, {1, 13})})});
  seeds.push_back({"livox2_zero_stamp", Input({0}, {Template(kLivox2, 2, 8, 0, 0, {1, 14, 0})})});
  seeds.push_back({"ouster_then_time_type_changes",
                   Input({0}, {Template(kOuster, 2, 8),
                               Template(kOuster, 2, 8, 0, 0, {1, 8, 4, PointField::FLOAT32})})});
  seeds.push_back({"velodyne_then_time_field_gone",
                   Input({0}, {Template(kVelodyne, 4, 8), Template(kVelodyne, 4, 8, 0, 0, {1, 11, 5})})});
  seeds.push_back({"robosense_three_clouds",
                   Input({0}, {Template(kRoboSense, 4, 8), Template(kRoboSense, 4, 8, 0, 3),
                               Template(kRoboSense, 2, 4)})});
  // Raw clouds (mode 0): the same layouts as explicit bytes, for the fuzzer to edit.
  seeds.push_back({"raw_ouster_2x4", Input({0}, {RawOf(Template(kOuster, 2, 4))})});
  seeds.push_back({"raw_velodyne_8", Input({0}, {RawOf(Template(kVelodyne, 2, 4))})});
  seeds.push_back({"raw_hesai_4", Input({0}, {RawOf(Template(kHesai, 1, 4))})});
  seeds.push_back({"raw_livox_4", Input({0}, {RawOf(Template(kLivox, 1, 4))})});
  seeds.push_back({"raw_float64_4", Input({0}, {RawOf(Template(kFloat64, 1, 4))})});
  seeds.push_back({"raw_empty", {0}});
  return seeds;
}

}  // namespace clic::fuzz

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace clic::fuzz;
  ByteReader in(data, size);
  const clic::ros_shell::PointCloudOptions options = DecodeOptions(&in);
  // Debug level: every message is formatted (and dropped by the sink).
  clic::ros_shell::PointCloudConverter conv(options,
                                            clic::Logger(std::make_shared<NullSink>(), clic::LogLevel::kDebug));
  const int clouds = 1 + in.U8() % 3;
  for (int k = 0; k < clouds; ++k) {
    const uint8_t mode = in.U8();  // bit 0: template (else raw); bits 1-2 both set: no error string
    sensor_msgs::PointCloud2 msg;
    if (mode & 1) {
      msg = BuildLayout(&in);
      Corrupt(&in, &msg);
    } else {
      msg = DecodeRaw(&in);
    }
    ConvertAndCheck(&conv, msg, (mode & 6) != 6);
  }
  return 0;
}
