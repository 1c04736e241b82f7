// libFuzzer target: sensor_msgs/Imu -> ImuSample (ConvertImu), up to 16 messages an input. Checks with
// CLIC_ASSERT what the header promises: acceptance exactly when the stamp is non-zero and the angular
// velocity and linear acceleration are finite; then the stamp in ns and the values bit for bit; else an
// error naming the first problem and the output untouched. Built by scripts/fuzz (clang, libFuzzer,
// ASan, UBSan) and, with replay_main.cpp, as the CTest replay fuzz_imu_replay (gcc).
//
// Input per message: stamp (sec, nsec: raw uint32), angular velocity and linear acceleration (3 numbers
// each), orientation (4), then the three covariances (a tag byte: zeros, -1 "not provided", or 9
// numbers). A number is a tag byte then, by tag, a raw double, NaN, +-inf, +-DBL_MAX, a denormal, a
// small realistic value or +-0. Reads past the end of the input yield zeros.
#include <sensor_msgs/Imu.h>

#include <boost/array.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "clic/common/assert.h"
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

constexpr int kMaxMessages = 16;


/// A double by tag (see the file comment): the special values each one byte away.
double Number(ByteReader* in) {
  const uint8_t tag = in->U8();
  const double sign = (tag & 0x80) ? -1.0 : 1.0;
  switch (tag & 7) {
    case 0: return in->Raw<double>();
    case 1: return std::numeric_limits<double>::quiet_NaN();
    case 2: return sign * std::numeric_limits<double>::infinity();
    case 3: return sign * std::numeric_limits<double>::max();
    case 4: return sign * std::numeric_limits<double>::denorm_min();
    case 5: return in->Raw<int16_t>() / 256.0;  // +-128, e.g. rad/s or m/s^2
    case 6: return in->Raw<float>();
    default: return sign * 0.0;
  }
}

void Covariance(ByteReader* in, boost::array<double, 9>* c) {
  const uint8_t tag = in->U8();
  c->fill(0.0);
  if (tag % 3 == 1) (*c)[0] = -1.0;  // REP 145: "not provided"
  if (tag % 3 == 2) {
    for (double& v : *c) v = Number(in);
  }
}

sensor_msgs::Imu DecodeImu(ByteReader* in) {
  sensor_msgs::Imu m;
  m.header.frame_id = "imu";
  m.header.stamp.sec = in->Raw<uint32_t>();  // set directly: ros::Time's constructor would normalize nsec
  m.header.stamp.nsec = in->Raw<uint32_t>();
  m.angular_velocity.x = Number(in);
  m.angular_velocity.y = Number(in);
  m.angular_velocity.z = Number(in);
  m.linear_acceleration.x = Number(in);
  m.linear_acceleration.y = Number(in);
  m.linear_acceleration.z = Number(in);
  m.orientation.x = Number(in);
  m.orientation.y = Number(in);
  m.orientation.z = Number(in);
  m.orientation.w = Number(in);
  Covariance(in, &m.orientation_covariance);
  Covariance(in, &m.angular_velocity_covariance);
  Covariance(in, &m.linear_acceleration_covariance);
  return m;
}

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof(double)) == 0; }

bool Finite(const geometry_msgs::Vector3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

/// Converts one message (with and without an error string) and checks the result against the header.
void ConvertAndCheck(const sensor_msgs::Imu& m) {
  const int64_t t_ns = static_cast<int64_t>(m.header.stamp.sec) * kNsPerSec + m.header.stamp.nsec;
  const char* problem = t_ns == 0                         ? "stamp"
                        : !Finite(m.angular_velocity)    ? "angular_velocity"
                        : !Finite(m.linear_acceleration) ? "linear_acceleration"
                                                         : nullptr;
  ImuSample s;
  s.t_ns = -5;
  s.gyro = Eigen::Vector3d(1, 2, 3);
  s.accel = Eigen::Vector3d(4, 5, 6);
  const ImuSample untouched = s;
  std::string error;
  const bool ok = ros_shell::ConvertImu(m, &s, &error);
  CLIC_ASSERT(ok == (problem == nullptr), "accepted a bad sample or rejected a good one");
  ImuSample s_null = untouched;
  CLIC_ASSERT(ros_shell::ConvertImu(m, &s_null, nullptr) == ok, "the result depends on the error pointer");
  if (!ok) {
    CLIC_ASSERT(error.find(problem) != std::string::npos, "the error does not name the first problem");
    CLIC_ASSERT(s.t_ns == untouched.t_ns && s.gyro == untouched.gyro && s.accel == untouched.accel,
                "a rejected message wrote the output");
    return;
  }
  CLIC_ASSERT(s.t_ns == t_ns && s.t_ns == ros_shell::ToNs(m.header.stamp), "the sample time is not the stamp");
  CLIC_ASSERT(SameBits(s.gyro.x(), m.angular_velocity.x) && SameBits(s.gyro.y(), m.angular_velocity.y) &&
                  SameBits(s.gyro.z(), m.angular_velocity.z),
              "gyro differs from angular_velocity");
  CLIC_ASSERT(SameBits(s.accel.x(), m.linear_acceleration.x) && SameBits(s.accel.y(), m.linear_acceleration.y) &&
                  SameBits(s.accel.z(), m.linear_acceleration.z),
              "accel differs from linear_acceleration");
  CLIC_ASSERT(s.gyro.allFinite() && s.accel.allFinite(), "a non-finite sample accepted");
  CLIC_ASSERT(s_null.t_ns == s.t_ns && s_null.gyro == s.gyro && s_null.accel == s.accel,
              "the output depends on the error pointer");
}

/// Raw bytes of a message: stamp, then tagged numbers (tag 5: int16 / 256).
class ImuBytes {
 public:
  ImuBytes& Stamp(uint32_t sec, uint32_t nsec) { return Raw(sec).Raw(nsec); }
  ImuBytes& Value(double v) {  // multiples of 1/256 within int16 as tag 5, else raw (tag 0)
    const double q = v * 256.0;
    if (q == std::round(q) && std::abs(q) < 32767.0) return U8(5).Raw(static_cast<int16_t>(q));
    return U8(0).Raw(v);
  }
  ImuBytes& U8(uint8_t b) {
    bytes.push_back(b);
    return *this;
  }
  template <typename T>
  ImuBytes& Raw(T v) {
    uint8_t b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    bytes.insert(bytes.end(), b, b + sizeof(T));
    return *this;
  }
  /// gyro, accel, identity orientation and "not provided" covariances.
  ImuBytes& Message(uint32_t sec, uint32_t nsec, const Eigen::Vector3d& gyro, const Eigen::Vector3d& accel) {
    Stamp(sec, nsec);
    for (int k = 0; k < 3; ++k) Value(gyro[k]);
    for (int k = 0; k < 3; ++k) Value(accel[k]);
    Value(0).Value(0).Value(0).Value(1);
    return U8(1).U8(1).U8(1);
  }
  std::vector<uint8_t> bytes;
};

}  // namespace

std::vector<Seed> FuzzSeeds() {
  const Eigen::Vector3d g(0.01171875, -0.0234375, 0.5), a(0.25, -0.5, 9.8125);
  std::vector<Seed> seeds;
  seeds.push_back({"still", ImuBytes().Message(1600000000, 123456789, Eigen::Vector3d::Zero(), {0, 0, 9.8125}).bytes});
  seeds.push_back({"moving", ImuBytes().Message(1600000000, 5000000, g, a).bytes});
  seeds.push_back({"raw_doubles", ImuBytes().Stamp(1600000001, 0).U8(0).Raw(0.1).U8(0).Raw(-0.2).U8(0).Raw(0.3)
                                      .U8(0).Raw(1.5).U8(0).Raw(-2.5).U8(0).Raw(-9.81).bytes});
  seeds.push_back({"zero_stamp", ImuBytes().Message(0, 0, g, a).bytes});
  seeds.push_back({"nsec_only", ImuBytes().Message(0, 1, g, a).bytes});
  seeds.push_back({"nsec_not_normalized", ImuBytes().Message(7, 2999999999u, g, a).bytes});
  seeds.push_back({"max_stamp", ImuBytes().Message(0xFFFFFFFFu, 0xFFFFFFFFu, g, a).bytes});
  ImuBytes nan_gyro;
  nan_gyro.Stamp(1600000000, 1).U8(5).Raw(int16_t{3}).U8(1);  // gyro y NaN; the rest zeros
  seeds.push_back({"nan_gyro", nan_gyro.bytes});
  ImuBytes inf_accel;
  inf_accel.Stamp(1600000000, 2).U8(7).U8(7).U8(7).U8(7).U8(7).U8(0x82);  // accel z -inf
  seeds.push_back({"inf_accel", inf_accel.bytes});
  ImuBytes extremes;
  extremes.Stamp(1600000000, 3).U8(3).U8(0x83).U8(4).U8(0x84).U8(0x87).U8(6).Raw(1e30f);
  seeds.push_back({"extremes", extremes.bytes});
  ImuBytes covariances;
  covariances.Message(1600000000, 4, g, a);
  covariances.bytes.resize(covariances.bytes.size() - 3);
  covariances.U8(2);
  for (int k = 0; k < 9; ++k) covariances.Value(k % 4 == 0 ? 0.0025 : 0.0);
  covariances.U8(0).U8(2).U8(1).U8(2).U8(0x81);  // a NaN in the last covariance
  seeds.push_back({"covariances", covariances.bytes});
  ImuBytes stream;
  for (uint32_t k = 0; k < 8; ++k) stream.Message(1600000000, 5000000 * k, g * static_cast<double>(k), a);
  seeds.push_back({"stream_of_8", stream.bytes});
  return seeds;
}

}  // namespace clic::fuzz

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  clic::fuzz::ByteReader in(data, size);
  for (int k = 0; k < clic::fuzz::kMaxMessages && (k == 0 || in.Remaining() > 0); ++k) {
    clic::fuzz::ConvertAndCheck(clic::fuzz::DecodeImu(&in));
  }
  return 0;
}
