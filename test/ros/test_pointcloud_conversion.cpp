// PointCloud2 / Imu -> LidarScan / ImuSample: the datasets' layouts (../shared/DATASETS.md, as
// src/ros/sim_bag_writer.cpp writes them), unit detection, invalid points, and every rejection.
#include "clic/ros/pointcloud_conversion.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <random>
#include <vector>

#include "clic/common/time.h"
#include "clic/ros/sim_bag_writer.h"
#include "clic/ros/time_conversions.h"
#include "support/numeric.h"

namespace clic::ros_shell {
namespace {

using sensor_msgs::PointField;
using ::testing::HasSubstr;

constexpr int64_t kStamp = 1600000000123456789LL;  // a Unix-like header stamp (ns)
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

class RecordingSink : public LogSink {
 public:
  void Write(LogLevel level, std::string_view message) override { lines.emplace_back(level, std::string(message)); }
  int Count(LogLevel level) const {
    int n = 0;
    for (const auto& l : lines) n += l.first == level;
    return n;
  }
  std::vector<std::pair<LogLevel, std::string>> lines;
};

struct Field {
  std::string name;
  uint32_t offset;
  uint8_t type;
};

/// A little-endian cloud with the given fields, zero-filled; row_step = width * point_step + row_pad.
sensor_msgs::PointCloud2 MakeCloud(const std::vector<Field>& fields, uint32_t point_step, uint32_t width,
                                   uint32_t height, int64_t stamp_ns = kStamp, uint32_t row_pad = 0) {
  sensor_msgs::PointCloud2 c;
  c.header.stamp = FromNs(stamp_ns);
  c.header.frame_id = "lidar";
  for (const Field& f : fields) {
    PointField pf;
    pf.name = f.name;
    pf.offset = f.offset;
    pf.datatype = f.type;
    pf.count = 1;
    c.fields.push_back(pf);
  }
  c.point_step = point_step;
  c.width = width;
  c.height = height;
  c.row_step = width * point_step + row_pad;
  c.is_bigendian = false;
  c.is_dense = false;
  c.data.assign(static_cast<size_t>(c.row_step) * height, 0);
  return c;
}

template <typename T>
void Store(uint8_t* d, double v) {
  const T t = static_cast<T>(v);
  std::memcpy(d, &t, sizeof(T));
}

/// Writes `v` into field `name` of point i (row-major) with the field's own datatype.
void Put(sensor_msgs::PointCloud2* c, size_t i, const std::string& name, double v) {
  const PointField* f = nullptr;
  for (const PointField& pf : c->fields) {
    if (pf.name == name) f = &pf;
  }
  ASSERT_NE(f, nullptr) << name;
  uint8_t* d = c->data.data() + (i / c->width) * c->row_step + (i % c->width) * c->point_step + f->offset;
  switch (f->datatype) {
    case PointField::INT8: Store<int8_t>(d, v); break;
    case PointField::UINT8: Store<uint8_t>(d, v); break;
    case PointField::INT16: Store<int16_t>(d, v); break;
    case PointField::UINT16: Store<uint16_t>(d, v); break;
    case PointField::INT32: Store<int32_t>(d, v); break;
    case PointField::UINT32: Store<uint32_t>(d, v); break;
    case PointField::FLOAT32: Store<float>(d, v); break;
    case PointField::FLOAT64: Store<double>(d, v); break;
    default: FAIL() << "bad datatype";
  }
}

void PutXyz(sensor_msgs::PointCloud2* c, size_t i, double x, double y, double z) {
  Put(c, i, "x", x);
  Put(c, i, "y", y);
  Put(c, i, "z", z);
}

/// Ouster OS1 (legacy driver), as FillOuster writes it.
std::vector<Field> OusterFields() {
  return {{"x", 0, PointField::FLOAT32},          {"y", 4, PointField::FLOAT32},
          {"z", 8, PointField::FLOAT32},          {"intensity", 16, PointField::FLOAT32},
          {"t", 20, PointField::UINT32},          {"reflectivity", 24, PointField::UINT16},
          {"ring", 26, PointField::UINT8},        {"noise", 28, PointField::UINT16},
          {"range", 32, PointField::UINT32}};
}
/// Velodyne XYZIRT, packed 22 bytes, as FillVelodyne writes it ('time' unaligned at 18).
std::vector<Field> VelodyneFields() {
  return {{"x", 0, PointField::FLOAT32},         {"y", 4, PointField::FLOAT32},
          {"z", 8, PointField::FLOAT32},         {"intensity", 12, PointField::FLOAT32},
          {"ring", 16, PointField::UINT16},      {"time", 18, PointField::FLOAT32}};
}
std::vector<Field> XyzAnd(const std::vector<Field>& more) {
  std::vector<Field> f = {{"x", 0, PointField::FLOAT32}, {"y", 4, PointField::FLOAT32}, {"z", 8, PointField::FLOAT32}};
  f.insert(f.end(), more.begin(), more.end());
  return f;
}

/// An OS1 scan of `rows` x `cols`: t = column * 1e8 / cols ns (+ t0_ns), x = 1 + column, y = row.
sensor_msgs::PointCloud2 OusterCloud(uint32_t rows, uint32_t cols, int64_t stamp_ns, uint32_t t0_ns = 0) {
  sensor_msgs::PointCloud2 c = MakeCloud(OusterFields(), 48, cols, rows, stamp_ns);
  for (uint32_t r = 0; r < rows; ++r) {
    for (uint32_t col = 0; col < cols; ++col) {
      const size_t i = static_cast<size_t>(r) * cols + col;
      PutXyz(&c, i, 1.0 + col, r, 0.5);
      Put(&c, i, "intensity", 10.0 * r + col);
      Put(&c, i, "t", t0_ns + 100000000.0 * col / cols);
      Put(&c, i, "ring", r);
      Put(&c, i, "range", 1000.0 * (1 + col));
    }
  }
  return c;
}

int64_t OusterT(uint32_t col, uint32_t cols) { return 100000000LL * col / cols; }  // as the simulator's columns

// ------------------------------------------------------------------------------- dataset layouts

TEST(PointCloudConversion, OusterOrganizedScanStart) {
  auto sink = std::make_shared<RecordingSink>();
  PointCloudConverter conv(PointCloudOptions{}, Logger(sink));
  sensor_msgs::PointCloud2 c = OusterCloud(4, 32, kStamp, 17);
  std::memset(c.data.data() + (1 * 32 + 5) * 48, 0, 48);  // the driver's no-return: all zero
  LidarScan scan;
  std::string error;
  ASSERT_TRUE(conv.Convert(c, &scan, &error)) << error;
  ASSERT_EQ(scan.points.size(), 4u * 32 - 1);
  EXPECT_EQ(conv.Stats().dropped_zero, 1u);
  EXPECT_EQ(scan.rings, 4);
  EXPECT_EQ(scan.lidar, 0);
  size_t k = 0;
  for (uint32_t r = 0; r < 4; ++r) {
    for (uint32_t col = 0; col < 32; ++col) {
      if (r == 1 && col == 5) continue;
      const LidarPoint& p = scan.points[k++];
      EXPECT_EQ(p.t_ns, kStamp + 17 + OusterT(col, 32)) << r << " " << col;  // exact to the ns
      EXPECT_EQ(p.ring, r);
      EXPECT_EQ(p.column, col);
      EXPECT_EQ(p.p, Eigen::Vector3f(1.0f + col, r, 0.5f));
      EXPECT_EQ(p.intensity, 10.0f * r + col);
    }
  }
  EXPECT_EQ(scan.start_ns, kStamp + 17);
  EXPECT_EQ(scan.end_ns, kStamp + 17 + OusterT(31, 32));
  ASSERT_TRUE(conv.Time().has_value());
  EXPECT_EQ(conv.Time()->name, "t");
  EXPECT_EQ(conv.Time()->offset, 20u);
  EXPECT_EQ(conv.Time()->to_ns, 1.0);
  EXPECT_FALSE(conv.Time()->absolute);
  EXPECT_EQ(conv.Time()->Describe(), "'t' (uint32, ns, relative to the scan start)");
  ASSERT_EQ(sink->lines.size(), 1u);
  EXPECT_EQ(sink->lines[0].first, LogLevel::kInfo);
  EXPECT_THAT(sink->lines[0].second,
              HasSubstr("lidar 0: per-point time from field 't' (uint32, ns, relative to the scan start)"));
}

TEST(PointCloudConversion, OusterScanEndStampNtuViral) {
  PointCloudOptions o;
  o.lidar_index = 1;
  o.stamp = StampConvention::kScanEnd;
  o.scan_period_s = 0.1;
  PointCloudConverter conv(o, Logger(std::make_shared<RecordingSink>()));
  const sensor_msgs::PointCloud2 c = OusterCloud(16, 1024, kStamp);
  LidarScan scan;
  std::string error;
  ASSERT_TRUE(conv.Convert(c, &scan, &error)) << error;
  ASSERT_EQ(scan.points.size(), 16u * 1024);
  EXPECT_EQ(scan.lidar, 1);
  EXPECT_EQ(scan.rings, 16);
  EXPECT_EQ(scan.start_ns, kStamp - 100000000);  // first column at stamp - 0.1 s
  EXPECT_EQ(scan.end_ns, kStamp - 100000000 + OusterT(1023, 1024));
  EXPECT_LT(scan.end_ns, kStamp);
  for (size_t i = 0; i < scan.points.size(); ++i) {
    ASSERT_EQ(scan.points[i].t_ns, kStamp - 100000000 + OusterT(i % 1024, 1024)) << i;
    ASSERT_EQ(scan.points[i].column, i % 1024);
    ASSERT_EQ(scan.points[i].ring, i / 1024);
  }
}

TEST(PointCloudConversion, VelodynePacked22BytePoints) {
  PointCloudConverter conv(PointCloudOptions{}, Logger(std::make_shared<RecordingSink>()));
  // VLP-16 firing order within a column (ring = laser's elevation order).
  const int kRingOfLaser[16] = {0, 8, 1, 9, 2, 10, 3, 11, 4, 12, 5, 13, 6, 14, 7, 15};
  const int kColumns = 51;
  sensor_msgs::PointCloud2 c = MakeCloud(VelodyneFields(), 22, 16 * kColumns, 1);
  std::vector<double> truth_s;
  for (int col = 0; col < kColumns; ++col) {
    for (int l = 0; l < 16; ++l) {
      const size_t i = static_cast<size_t>(col) * 16 + l;
      const double t = col * 55.296e-6 * 35 + l * 2.304e-6;  // s after the stamp (the scan start)
      PutXyz(&c, i, 0.1 * col + 0.3, -0.2 * l, 1.5);
      Put(&c, i, "intensity", l + 0.25);
      Put(&c, i, "ring", kRingOfLaser[l]);
      Put(&c, i, "time", t);
      truth_s.push_back(t);
    }
  }
  LidarScan scan;
  std::string error;
  ASSERT_TRUE(conv.Convert(c, &scan, &error)) << error;
  ASSERT_EQ(scan.points.size(), truth_s.size());
  EXPECT_EQ(scan.rings, 16);
  EXPECT_EQ(conv.Time()->Describe(), "'time' (float32, s, relative to the scan start)");
  EXPECT_EQ(conv.Time()->offset, 18u);
  for (size_t i = 0; i < truth_s.size(); ++i) {
    const LidarPoint& p = scan.points[i];
    const float t_f = static_cast<float>(truth_s[i]);
    // Exact to the ns for the float the cloud holds; within float32 precision (~4 ns) of the truth.
    EXPECT_EQ(p.t_ns, kStamp + std::llround(static_cast<double>(t_f) * 1e9)) << i;
    EXPECT_NEAR(static_cast<double>(p.t_ns - kStamp), truth_s[i] * 1e9, 8.0) << i;
    EXPECT_EQ(p.ring, kRingOfLaser[i % 16]);
    EXPECT_EQ(p.column, i / 16) << "order of appearance within the ring";
    EXPECT_EQ(p.p, Eigen::Vector3f(static_cast<float>(0.1 * (i / 16) + 0.3), static_cast<float>(-0.2 * (i % 16)), 1.5f));
    EXPECT_EQ(p.intensity, (i % 16) + 0.25f);
  }
  EXPECT_EQ(scan.start_ns, kStamp);
  EXPECT_EQ(scan.end_ns, kStamp + std::llround(static_cast<double>(static_cast<float>(truth_s.back())) * 1e9));
}

TEST(PointCloudConversion, LivoxOffsetTimeNanoseconds) {
  PointCloudConverter conv(PointCloudOptions{}, Logger(std::make_shared<RecordingSink>()));
  // intensity uint8 and an unaligned uint32 offset_time; no ring field.
  sensor_msgs::PointCloud2 c =
      MakeCloud(XyzAnd({{"intensity", 12, PointField::UINT8}, {"offset_time", 13, PointField::UINT32}}), 17, 96, 1);
  for (size_t i = 0; i < 96; ++i) {
    PutXyz(&c, i, 5.0 + i, 0.1 * i, -1.0);
    Put(&c, i, "intensity", 200 - i);
    Put(&c, i, "offset_time", 1041667.0 * i + 3);
  }
  LidarScan scan;
  std::string error;
  ASSERT_TRUE(conv.Convert(c, &scan, &error)) << error;
  ASSERT_EQ(scan.points.size(), 96u);
  EXPECT_EQ(conv.Time()->Describe(), "'offset_time' (uint32, ns, relative to the scan start)");
  for (size_t i = 0; i < 96; ++i) {
    EXPECT_EQ(scan.points[i].t_ns, kStamp + 1041667LL * static_cast<int64_t>(i) + 3);
    EXPECT_EQ(scan.points[i].ring, 0);
    EXPECT_EQ(scan.points[i].column, i);
    EXPECT_EQ(scan.points[i].intensity, 200.0f - i);
  }
  EXPECT_EQ(scan.rings, 1);
  EXPECT_EQ(scan.start_ns, kStamp + 3);
  EXPECT_EQ(scan.end_ns, kStamp + 1041667LL * 95 + 3);
}

TEST(PointCloudConversion, HesaiAbsoluteFloat64Seconds) {
  PointCloudOptions o;
  o.stamp = StampConvention::kScanEnd;  // irrelevant for absolute times
  PointCloudConverter conv(o, Logger(std::make_shared<RecordingSink>()));
  sensor_msgs::PointCloud2 c = MakeCloud(XyzAnd({{"intensity", 12, PointField::FLOAT32},
                                                 {"timestamp", 24, PointField::FLOAT64},
                                                 {"ring", 32, PointField::UINT16}}),
                                         48, 1000, 1, kStamp + 777);
  for (size_t i = 0; i < 1000; ++i) {
    PutXyz(&c, i, 1.0, 2.0, 3.0 + i);
    Put(&c, i, "timestamp", 1600000000.0 + i * 1e-4);
    Put(&c, i, "ring", i % 32);
  }
  LidarScan scan;
  std::string error;
  ASSERT_TRUE(conv.Convert(c, &scan, &error)) << error;
  ASSERT_EQ(scan.points.size(), 1000u);
  EXPECT_TRUE(conv.Time()->absolute);
  EXPECT_EQ(conv.Time()->Describe(), "'timestamp' (float64, s, absolute)");
  for (size_t i = 0; i < 1000; ++i) {
    // A double holds 1.6e9 s to 2.4e-7 s: the ns value is right to about half of that.
    EXPECT_NEAR(static_cast<double>(scan.points[i].t_ns - 1600000000000000000LL), i * 1e5, 150.0) << i;
    EXPECT_EQ(scan.points[i].column, i / 32);
    EXPECT_EQ(scan.points[i].ring, i % 32);
  }
  EXPECT_EQ(scan.rings, 32);
  EXPECT_NEAR(static_cast<double>(scan.start_ns - 1600000000000000000LL), 0.0, 150.0);
  EXPECT_NEAR(static_cast<double>(scan.end_ns - 1600000000000000000LL), 999e5, 150.0);
}

TEST(PointCloudConversion, AbsoluteFloat64NanosecondsDetected) {
  // livox_ros_driver2 publishes 'timestamp' as float64 Unix nanoseconds.
  PointCloudConverter conv(PointCloudOptions{}, Logger(std::make_shared<RecordingSink>()));
  sensor_msgs::PointCloud2 c = MakeCloud(XyzAnd({{"timestamp", 12, PointField::FLOAT64}}), 20, 100, 1);
  for (size_t i = 0; i < 100; ++i) {
    PutXyz(&c, i, 1.0, 1.0, 1.0);
    Put(&c, i, "timestamp", 1.6e18 + i * 1e6);
  }
  LidarScan scan;
  std::string error;
  ASSERT_TRUE(conv.Convert(c, &scan, &error)) << error;
  EXPECT_EQ(conv.Time()->Describe(), "'timestamp' (float64, ns, absolute)");
  for (size_t i = 0; i < 100; ++i) {
    EXPECT_NEAR(static_cast<double>(scan.points[i].t_ns - 1600000000000000000LL), i * 1e6, 256.0);
  }
}

TEST(PointCloudConversion, Float64Coordinates) {
  PointCloudConverter conv(PointCloudOptions{}, Logger(std::make_shared<RecordingSink>()));
  sensor_msgs::PointCloud2 c = MakeCloud({{"x", 0, PointField::FLOAT64},
                                          {"y", 8, PointField::FLOAT64},
                                          {"z", 16, PointField::FLOAT64},
                                          {"intensity", 24, PointField::FLOAT64},
                                          {"t", 32, PointField::UINT32}},
                                         36, 10, 1);
  for (size_t i = 0; i < 10; ++i) {
    PutXyz(&c, i, -12.25 + i, 3.5, 0.125 * i + 0.125);
    Put(&c, i, "intensity", 0.5 * i);
    Put(&c, i, "t", 1e7 * i);
  }
  LidarScan scan;
  std::string error;
  ASSERT_TRUE(conv.Convert(c, &scan, &error)) << error;
  ASSERT_EQ(scan.points.size(), 10u);
  for (size_t i = 0; i < 10; ++i) {
    EXPECT_EQ(scan.points[i].p, Eigen::Vector3f(-12.25f + i, 3.5f, 0.125f * i + 0.125f));
    EXPECT_EQ(scan.points[i].intensity, 0.5f * i);
    EXPECT_EQ(scan.points[i].t_ns, kStamp + 10000000LL * static_cast<int64_t>(i));
  }
}

TEST(PointCloudConversion, MillisecondAndMicrosecondUnitsDetected) {
  {
    PointCloudConverter conv(PointCloudOptions{}, Logger(std::make_shared<RecordingSink>()));
    sensor_msgs::PointCloud2 c = MakeCloud(XyzAnd({{"time", 12, PointField::FLOAT32}}), 16, 80, 1);
    for (size_t i = 0; i < 80; ++i) {
      PutXyz(&c, i, 1.0, 0.0, 0.0);
      Put(&c, i, "time", 1.25 * i);  // ms: spans 98.75 ms
    }
    LidarScan scan;
    std::string error;
    ASSERT_TRUE(conv.Convert(c, &scan, &error)) << error;
    EXPECT_EQ(conv.Time()->to_ns, 1e6);
    EXPECT_EQ(conv.Time()->Describe(), "'time' (float32, ms, relative to the scan start)");
    for (size_t i = 0; i < 80; ++i) EXPECT_EQ(scan.points[i].t_ns, kStamp + 1250000LL * static_cast<int64_t>(i));
  }
  {
    PointCloudConverter conv(PointCloudOptions{}, Logger(std::make_shared<RecordingSink>()));
    sensor_msgs::PointCloud2 c = MakeCloud(XyzAnd({{"ts", 12, PointField::UINT32}}), 16, 80, 1);
    for (size_t i = 0; i < 80; ++i) {
      PutXyz(&c, i, 1.0, 0.0, 0.0);
      Put(&c, i, "ts", 1250.0 * i + 1);  // us
    }
    LidarScan scan;
    std::string error;
    ASSERT_TRUE(conv.Convert(c, &scan, &error)) << error;
    EXPECT_EQ(conv.Time()->to_ns, 1e3);
    for (size_t i = 0; i < 80; ++i) EXPECT_EQ(scan.points[i].t_ns, kStamp + 1250000LL * static_cast<int64_t>(i) + 1000);
  }
}

// ------------------------------------------------------------------------------- rings, columns

TEST(PointCloudConversion, OrganizedWithoutRingUsesRowsAndHonoursRowStep) {
  PointCloudConverter conv(PointCloudOptions{}, Logger(std::make_shared<RecordingSink>()));
  // Rows padded by 12 bytes: the reader must address rows by row_step.
  sensor_msgs::PointCloud2 c = MakeCloud(XyzAnd({{"t", 12, PointField::UINT32}}), 16, 5, 3, kStamp, 12);
  for (size_t i = 0; i < 15; ++i) {
    PutXyz(&c, i, 1.0 + i, 0.0, 0.0);
    Put(&c, i, "t", 2e7 * (i % 5));
  }
  LidarScan scan;
  std::string error;
  ASSERT_TRUE(conv.Convert(c, &scan, &error)) << error;
  ASSERT_EQ(scan.points.size(), 15u);
  EXPECT_EQ(scan.rings, 3);
  for (size_t i = 0; i < 15; ++i) {
    EXPECT_EQ(scan.points[i].p.x(), 1.0f + i);
    EXPECT_EQ(scan.points[i].ring, i / 5);
    EXPECT_EQ(scan.points[i].column, i % 5);
    EXPECT_EQ(scan.points[i].t_ns, kStamp + 20000000LL * static_cast<int64_t>(i % 5));
  }
}

TEST(PointCloudConversion, UnorganizedColumnsCountWithinEachRing) {
  PointCloudConverter conv(PointCloudOptions{}, Logger(std::make_shared<RecordingSink>()));
  sensor_msgs::PointCloud2 c =
      MakeCloud(XyzAnd({{"ring", 12, PointField::INT8}, {"t", 13, PointField::UINT32}}), 17, 7, 1);
  const int rings[7] = {0, 2, 0, 2, 5, 0, 2};
  const uint32_t columns[7] = {0, 0, 1, 1, 0, 2, 2};
  for (size_t i = 0; i < 7; ++i) {
    PutXyz(&c, i, 1.0, 1.0, 1.0);
    Put(&c, i, "ring", rings[i]);
    Put(&c, i, "t", 1.5e7 * i);
  }
  LidarScan scan;
  std::string error;
  ASSERT_TRUE(conv.Convert(c, &scan, &error)) << error;
  ASSERT_EQ(scan.points.size(), 7u);
  EXPECT_EQ(scan.rings, 6);  // max ring + 1
  for (size_t i = 0; i < 7; ++i) {
    EXPECT_EQ(scan.points[i].ring, rings[i]);
    EXPECT_EQ(scan.points[i].column, columns[i]) << i;
  }
}

TEST(PointCloudConversion, InvalidPointsDroppedAndCounted) {
  PointCloudConverter conv(PointCloudOptions{}, Logger(std::make_shared<RecordingSink>()));
  sensor_msgs::PointCloud2 c = MakeCloud(VelodyneFields(), 22, 10, 1);
  for (size_t i = 0; i < 10; ++i) {
    PutXyz(&c, i, 1.0 + i, 0.0, 0.0);
    Put(&c, i, "time", 0.01 * i);
    Put(&c, i, "ring", i % 2);
  }
  Put(&c, 1, "x", kNaN);
  Put(&c, 2, "y", kInf);
  Put(&c, 3, "z", -kInf);
  PutXyz(&c, 4, 0.0, 0.0, 0.0);
  Put(&c, 5, "time", kNaN);
  LidarScan scan;
  std::string error;
  ASSERT_TRUE(conv.Convert(c, &scan, &error)) << error;
  ASSERT_EQ(scan.points.size(), 5u);
  const int kept[5] = {0, 6, 7, 8, 9};
  const uint32_t columns[5] = {0, 1, 0, 2, 1};  // ring 0: points 0, 6, 8; ring 1: 7, 9
  for (int k = 0; k < 5; ++k) {
    EXPECT_EQ(scan.points[k].p.x(), 1.0f + kept[k]) << "order kept";
    EXPECT_EQ(scan.points[k].column, columns[k]) << k;
  }
  EXPECT_EQ(conv.Stats().dropped_non_finite, 3u);
  EXPECT_EQ(conv.Stats().dropped_zero, 1u);
  EXPECT_EQ(conv.Stats().dropped_bad_time, 1u);
  EXPECT_EQ(conv.Stats().points_kept, 5u);
  ASSERT_TRUE(conv.Convert(c, &scan, &error)) << error;
  EXPECT_EQ(conv.Stats().dropped_non_finite, 6u);  // counts accumulate
  EXPECT_EQ(conv.Stats().clouds_converted, 2u);
}

// ------------------------------------------------------------------------------- rejections

struct Rejection {
  std::string name;
  sensor_msgs::PointCloud2 cloud;
  std::string expected;  ///< substring of the error
};

std::vector<Rejection> BadClouds() {
  std::vector<Rejection> bad;
  const sensor_msgs::PointCloud2 good = OusterCloud(2, 10, kStamp);
  {
    sensor_msgs::PointCloud2 c = MakeCloud(XyzAnd({{"intensity", 12, PointField::FLOAT32}}), 16, 4, 1);
    bad.push_back({"no time field", c,
                   "lidar 0: cloud has no per-point time field (fields: x y z intensity); expected one of t, time, "
                   "timestamp, offset_time, time_offset, ts"});
  }
  {
    sensor_msgs::PointCloud2 c = good;
    c.is_bigendian = true;
    bad.push_back({"big-endian", c, "big-endian is not supported"});
  }
  {
    sensor_msgs::PointCloud2 c = good;
    c.data.resize(c.data.size() - 1);
    bad.push_back({"truncated", c, "cloud data has 959 bytes, fewer than width 10 x height 2 x point_step 48 = 960"});
  }
  {
    sensor_msgs::PointCloud2 c = good;
    c.fields.back().offset = 46;  // range: uint32 at 46..50 > 48
    bad.push_back({"field beyond point_step", c, "field 'range' (uint32 x1 at offset 46) ends at byte 50, beyond point_step 48"});
  }
  {
    sensor_msgs::PointCloud2 c = good;
    c.width = 0;
    c.row_step = 0;
    c.data.clear();
    bad.push_back({"empty", c, "empty cloud"});
  }
  {
    sensor_msgs::PointCloud2 c = good;
    c.fields[0].datatype = PointField::INT16;
    bad.push_back({"int16 x", c, "field 'x' has type int16; x, y, z must be float32 or float64"});
  }
  {
    sensor_msgs::PointCloud2 c = good;
    c.point_step = 0;
    bad.push_back({"point_step 0", c, "point_step is 0"});
  }
  {
    sensor_msgs::PointCloud2 c = good;
    c.row_step += 1;  // the second row would end 1 byte beyond the data
    bad.push_back({"row_step beyond data", c, "row_step 481 is inconsistent"});
  }
  {
    sensor_msgs::PointCloud2 c = good;
    c.row_step = 100;  // rows would overlap
    bad.push_back({"row_step too small", c, "row_step 100 is inconsistent"});
  }
  {
    sensor_msgs::PointCloud2 c = good;
    c.fields.erase(c.fields.begin() + 1);
    bad.push_back({"no y", c, "cloud has no 'y' field (fields: x z intensity t reflectivity ring noise range)"});
  }
  {
    sensor_msgs::PointCloud2 c = good;
    std::fill(c.data.begin(), c.data.end(), 0);
    bad.push_back({"all zero", c, "all 20 points dropped (non-finite 0, zero 20, bad time 0, bad ring 0)"});
  }
  {
    sensor_msgs::PointCloud2 c = good;
    c.header.stamp = ros::Time();
    bad.push_back({"zero stamp", c, "header stamp is zero"});
  }
  return bad;
}

TEST(PointCloudConversion, RejectsBadCloudsWithMessages) {
  for (const Rejection& r : BadClouds()) {
    SCOPED_TRACE(r.name);
    PointCloudConverter conv(PointCloudOptions{}, Logger(std::make_shared<RecordingSink>()));
    LidarScan scan;
    scan.points.resize(3);
    scan.start_ns = 42;
    std::string error;
    EXPECT_FALSE(conv.Convert(r.cloud, &scan, &error));
    EXPECT_THAT(error, HasSubstr(r.expected));
    EXPECT_EQ(scan.points.size(), 3u) << "the output is untouched";
    EXPECT_EQ(scan.start_ns, 42);
    EXPECT_FALSE(conv.Time().has_value());
    EXPECT_EQ(conv.Stats().clouds_rejected, 1u);
  }
}

TEST(PointCloudConversion, LogsEachCauseOncePerLidar) {
  auto sink = std::make_shared<RecordingSink>();
  const Logger log(sink);
  PointCloudConverter conv(PointCloudOptions{}, log);
  const std::vector<Rejection> bad = BadClouds();
  for (int repeat = 0; repeat < 3; ++repeat) {
    for (const Rejection& r : bad) {
      LidarScan scan;
      std::string error;
      EXPECT_FALSE(conv.Convert(r.cloud, &scan, &error));
    }
  }
  EXPECT_EQ(conv.Stats().clouds_rejected, 3 * bad.size());
  // Two row_step clouds share one cause; every other cloud is its own cause.
  ASSERT_EQ(sink->Count(LogLevel::kWarn), static_cast<int>(bad.size()) - 1);
  for (const Rejection& r : bad) {
    int n = 0;
    for (const auto& line : sink->lines) n += line.second.find(r.expected) != std::string::npos;
    EXPECT_EQ(n, r.name == "row_step too small" ? 0 : 1) << r.name;
  }
  EXPECT_THAT(sink->lines[0].second, HasSubstr("skipping such clouds"));
  // Good clouds: the detection is logged once.
  for (int repeat = 0; repeat < 3; ++repeat) {
    LidarScan scan;
    std::string error;
    EXPECT_TRUE(conv.Convert(OusterCloud(2, 10, kStamp), &scan, &error)) << error;
  }
  EXPECT_EQ(sink->Count(LogLevel::kInfo), 1);
  // Another LiDAR on the same logger reports its own causes.
  PointCloudOptions o1;
  o1.lidar_index = 1;
  PointCloudConverter conv1(o1, log);
  LidarScan scan;
  std::string error;
  EXPECT_FALSE(conv1.Convert(bad[0].cloud, &scan, &error));
  EXPECT_FALSE(conv1.Convert(bad[0].cloud, &scan, &error));
  EXPECT_EQ(sink->Count(LogLevel::kWarn), static_cast<int>(bad.size()));
  EXPECT_THAT(sink->lines.back().second, HasSubstr("lidar 1: cloud has no per-point time field"));
}

TEST(PointCloudConversion, RejectsATimeFieldThatChangesTypeOrIsFloat32Absolute) {
  PointCloudConverter conv(PointCloudOptions{}, Logger(std::make_shared<RecordingSink>()));
  LidarScan scan;
  std::string error;
  ASSERT_TRUE(conv.Convert(OusterCloud(2, 10, kStamp), &scan, &error)) << error;
  sensor_msgs::PointCloud2 c = OusterCloud(2, 10, kStamp);
  c.fields[4].datatype = PointField::FLOAT32;
  EXPECT_FALSE(conv.Convert(c, &scan, &error));
  EXPECT_THAT(error, HasSubstr("time field 't' changed type from uint32 to float32"));

  PointCloudConverter conv32(PointCloudOptions{}, Logger(std::make_shared<RecordingSink>()));
  sensor_msgs::PointCloud2 a = MakeCloud(XyzAnd({{"timestamp", 12, PointField::FLOAT32}}), 16, 4, 1);
  for (size_t i = 0; i < 4; ++i) {
    PutXyz(&a, i, 1.0, 1.0, 1.0);
    Put(&a, i, "timestamp", 1.6e9 + 0.03 * i);
  }
  EXPECT_FALSE(conv32.Convert(a, &scan, &error));
  EXPECT_THAT(error, HasSubstr("as float32"));
}

// ------------------------------------------------------------------------------- options

TEST(PointCloudConversion, TimeFieldOverride) {
  // Both 't' (a candidate, here garbage) and 'stamp_offset' (the real one, float64 s).
  sensor_msgs::PointCloud2 c =
      MakeCloud(XyzAnd({{"t", 12, PointField::UINT32}, {"stamp_offset", 16, PointField::FLOAT64}}), 24, 20, 1);
  for (size_t i = 0; i < 20; ++i) {
    PutXyz(&c, i, 1.0, 1.0, 1.0);
    Put(&c, i, "t", 7.0 * (19 - i));
    Put(&c, i, "stamp_offset", 0.005 * i);
  }
  PointCloudOptions o;
  o.time_field = "stamp_offset";
  PointCloudConverter conv(o, Logger(std::make_shared<RecordingSink>()));
  LidarScan scan;
  std::string error;
  ASSERT_TRUE(conv.Convert(c, &scan, &error)) << error;
  EXPECT_EQ(conv.Time()->name, "stamp_offset");
  for (size_t i = 0; i < 20; ++i) EXPECT_EQ(scan.points[i].t_ns, kStamp + 5000000LL * static_cast<int64_t>(i));

  o.time_field = "missing";
  PointCloudConverter missing(o, Logger(std::make_shared<RecordingSink>()));
  EXPECT_FALSE(missing.Convert(c, &scan, &error));
  EXPECT_THAT(error, HasSubstr("no numeric per-point time field 'missing' (set by time_field; fields: x y z t stamp_offset)"));
}

TEST(PointCloudConversion, TimeUnitOverride) {
  // 0..1000 us (a 1 ms sector) looks like ms by its spread; time_unit says what it is.
  sensor_msgs::PointCloud2 c = MakeCloud(XyzAnd({{"t", 12, PointField::UINT32}}), 16, 11, 1);
  for (size_t i = 0; i < 11; ++i) {
    PutXyz(&c, i, 1.0, 1.0, 1.0);
    Put(&c, i, "t", 100.0 * i);
  }
  LidarScan scan;
  std::string error;
  PointCloudConverter detected(PointCloudOptions{}, Logger(std::make_shared<RecordingSink>()));
  ASSERT_TRUE(detected.Convert(c, &scan, &error)) << error;
  EXPECT_EQ(detected.Time()->to_ns, 1e6);
  PointCloudOptions o;
  o.time_unit = "us";
  PointCloudConverter forced(o, Logger(std::make_shared<RecordingSink>()));
  ASSERT_TRUE(forced.Convert(c, &scan, &error)) << error;
  EXPECT_EQ(forced.Time()->to_ns, 1e3);
  for (size_t i = 0; i < 11; ++i) EXPECT_EQ(scan.points[i].t_ns, kStamp + 100000LL * static_cast<int64_t>(i));
  EXPECT_EQ(scan.end_ns, kStamp + 1000000);

  o.time_unit = "sec";
  PointCloudConverter bad(o, Logger(std::make_shared<RecordingSink>()));
  EXPECT_FALSE(bad.Convert(c, &scan, &error));
  EXPECT_THAT(error, HasSubstr("time_unit 'sec' is not one of s, ms, us, ns"));
}

// ------------------------------------------------------------------------------- robustness

TEST(PointCloudConversion, NeverReadsOutOfBoundsOnCorruptedHeaders) {
  // Random corruptions of sizes and offsets: Convert either succeeds or rejects, and every point
  // it returns came from inside the data (checked by running this under ASan as well).
  std::mt19937 rng(7);
  const sensor_msgs::PointCloud2 good = OusterCloud(4, 16, kStamp);
  std::uniform_int_distribution<int> what(0, 5), small(0, 100);
  int accepted = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    sensor_msgs::PointCloud2 c = good;
    for (int k = 0; k < 3; ++k) {
      switch (what(rng)) {
        case 0: c.width = small(rng); break;
        case 1: c.height = small(rng) % 8; break;
        case 2: c.point_step = small(rng); break;
        case 3: c.row_step = small(rng) * 16; break;
        case 4: c.fields[small(rng) % c.fields.size()].offset = small(rng); break;
        case 5: c.data.resize(c.data.size() * small(rng) / 100); break;
      }
    }
    PointCloudConverter conv(PointCloudOptions{}, Logger(std::make_shared<RecordingSink>()));
    LidarScan scan;
    std::string error;
    if (conv.Convert(c, &scan, &error)) {
      ++accepted;
      EXPECT_LE(scan.points.size(), static_cast<size_t>(c.width) * c.height);
    } else {
      EXPECT_FALSE(error.empty());
    }
  }
  EXPECT_GT(accepted, 0);
}

// ------------------------------------------------------------------------------- simulated bags

/// Forwards to the bag writer and keeps the simulator's scans (the ground truth of every point).
class TeeSink : public sim::SimSink {
 public:
  explicit TeeSink(SimBagWriter* writer) : writer_(writer) {}
  void Imu(const sim::ImuSample& s, int64_t stamp_ns, int64_t record_ns) override { writer_->Imu(s, stamp_ns, record_ns); }
  void Lidar(const sim::LidarScan& s, int64_t stamp_ns, int64_t record_ns) override {
    writer_->Lidar(s, stamp_ns, record_ns);
    scans[s.lidar].push_back(s);
  }
  void Image(const sim::ImageFrame& f, int64_t stamp_ns, int64_t record_ns) override {
    writer_->Image(f, stamp_ns, record_ns);
  }
  void Prism(const Eigen::Vector3d& p, int64_t stamp_ns, int64_t record_ns) override {
    writer_->Prism(p, stamp_ns, record_ns);
  }
  std::map<int, std::vector<sim::LidarScan>> scans;

 private:
  SimBagWriter* writer_;
};

/// Converts every cloud of a simulated bag and compares each point's time with the simulator's.
void CheckSimulatedBag(const std::string& layout_name, int64_t tolerance_ns) {
  sim::SimulatorOptions o;
  o.layout = layout_name;
  o.motion.kind = sim::MotionKind::kHandheld;
  o.motion.duration_s = 0.6;  // 0.3 s still, then moving: 5-6 scans a LiDAR
  o.motion.still_s = 0.3;
  o.motion.ramp_s = 0.2;
  o.camera = false;
  sim::Simulator sim;
  std::string error;
  ASSERT_TRUE(sim.Init(o, &error)) << error;
  const std::string path = (std::filesystem::temp_directory_path() / ("clic_test_pc_" + layout_name + ".bag")).string();
  SimBagWriter writer(path, sim.Layout());
  TeeSink tee(&writer);
  sim.Run(&tee);
  writer.Close();

  const sim::DatasetLayout& layout = sim.Layout();
  std::vector<PointCloudConverter> converters;
  std::map<std::string, int> lidar_of_topic;
  for (size_t l = 0; l < layout.lidars.size(); ++l) {
    PointCloudOptions po;
    po.lidar_index = static_cast<int>(l);
    po.stamp = layout.lidars[l].stamp_at_end ? StampConvention::kScanEnd : StampConvention::kScanStart;
    po.scan_period_s = 1.0 / layout.lidars[l].rate_hz;
    converters.emplace_back(po, Logger(std::make_shared<RecordingSink>()));
    lidar_of_topic[layout.lidars[l].topic] = static_cast<int>(l);
  }
  std::map<int, size_t> next;
  rosbag::Bag in(path);
  for (const rosbag::MessageInstance& m : rosbag::View(in)) {
    auto cloud = m.instantiate<sensor_msgs::PointCloud2>();
    if (!cloud) continue;
    const int l = lidar_of_topic.at(m.getTopic());
    ASSERT_LT(next[l], tee.scans[l].size());
    const sim::LidarScan& truth = tee.scans[l][next[l]++];
    LidarScan scan;
    ASSERT_TRUE(converters[l].Convert(*cloud, &scan, &error)) << error;
    size_t k = 0;
    for (size_t i = 0; i < truth.points.size(); ++i) {
      const sim::LidarPoint& p = truth.points[i];
      if (!p.valid) continue;
      ASSERT_LT(k, scan.points.size());
      const LidarPoint& q = scan.points[k++];
      ASSERT_NEAR(static_cast<double>(q.t_ns - o.start_stamp_ns), static_cast<double>(p.t_ns),
                  static_cast<double>(tolerance_ns)) << layout_name << " point " << i;
      ASSERT_EQ(q.ring, p.ring);
      ASSERT_EQ(q.p, p.p);
      if (truth.height > 1) {
        ASSERT_EQ(q.column, i % truth.width);
      }
    }
    EXPECT_EQ(k, scan.points.size());
    EXPECT_GE(scan.start_ns - o.start_stamp_ns, truth.start_ns);
    EXPECT_LT(scan.end_ns - o.start_stamp_ns, truth.end_ns);
  }
  ASSERT_EQ(tee.scans.size(), layout.lidars.size());
  for (const auto& [l, scans] : tee.scans) {
    EXPECT_GE(scans.size(), 5u);
    EXPECT_EQ(next[l], scans.size()) << "every scan converted";
  }
  std::filesystem::remove(path);
}

TEST(PointCloudConversion, SimulatedNtuViralBagTimesExact) { CheckSimulatedBag("viral", 0); }
TEST(PointCloudConversion, SimulatedNewerCollegeBagTimesExact) { CheckSimulatedBag("ncd", 0); }
// float32 seconds after the stamp: within float precision (2^-27 s ~ 7.5 ns below 0.125 s).
TEST(PointCloudConversion, SimulatedLviSamBagTimesToFloatPrecision) { CheckSimulatedBag("lvi", 8); }

// ------------------------------------------------------------------------------- IMU

TEST(ImuConversion, CopiesValuesAndStamp) {
  sensor_msgs::Imu msg;
  msg.header.stamp = FromNs(kStamp);
  msg.angular_velocity.x = 0.1;
  msg.angular_velocity.y = -0.2;
  msg.angular_velocity.z = 0.3;
  msg.linear_acceleration.x = 1.5;
  msg.linear_acceleration.y = -2.5;
  msg.linear_acceleration.z = -9.81;
  ImuSample s;
  std::string error;
  ASSERT_TRUE(ConvertImu(msg, &s, &error)) << error;
  EXPECT_EQ(s.t_ns, kStamp);
  EXPECT_EQ(s.gyro, Eigen::Vector3d(0.1, -0.2, 0.3));
  EXPECT_EQ(s.accel, Eigen::Vector3d(1.5, -2.5, -9.81));
}

TEST(ImuConversion, RejectsZeroStampAndNonFiniteValues) {
  sensor_msgs::Imu msg;
  msg.header.stamp = FromNs(kStamp);
  ImuSample s;
  s.t_ns = 5;
  std::string error;
  sensor_msgs::Imu zero = msg;
  zero.header.stamp = ros::Time();
  EXPECT_FALSE(ConvertImu(zero, &s, &error));
  EXPECT_THAT(error, HasSubstr("zero"));
  sensor_msgs::Imu nan_gyro = msg;
  nan_gyro.angular_velocity.y = kNaN;
  EXPECT_FALSE(ConvertImu(nan_gyro, &s, &error));
  EXPECT_THAT(error, HasSubstr("angular_velocity"));
  sensor_msgs::Imu inf_accel = msg;
  inf_accel.linear_acceleration.z = kInf;
  EXPECT_FALSE(ConvertImu(inf_accel, &s, &error));
  EXPECT_THAT(error, HasSubstr("linear_acceleration"));
  EXPECT_EQ(s.t_ns, 5) << "the output is untouched";
}

}  // namespace
}  // namespace clic::ros_shell
