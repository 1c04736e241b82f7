#pragma once
// Test support: runs the simulator straight into the estimator (no bag), and the APE of the result.
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <vector>

#include "clic/estimator/estimator.h"
#include "clic/estimator/session.h"
#include "clic/sim/simulator.h"

namespace clic::test {

/// A simulated scan as the estimator takes it (stamps: base + the simulator's time).
inline LidarScan ToLidarScan(const sim::LidarScan& scan, int64_t base) {
  LidarScan out;
  out.lidar = scan.lidar;
  out.start_ns = base + scan.start_ns;
  out.end_ns = out.start_ns;
  std::vector<uint32_t> per_ring(64, 0);  // unorganized: the order of appearance within each ring
  for (size_t i = 0; i < scan.points.size(); ++i) {
    const sim::LidarPoint& p = scan.points[i];
    if (!p.valid) continue;
    LidarPoint q;
    q.p = p.p;
    q.intensity = p.intensity;
    q.t_ns = base + p.t_ns;
    q.ring = p.ring;
    q.column = scan.height > 1 ? static_cast<uint32_t>(i % scan.width) : per_ring[p.ring]++;
    out.end_ns = std::max(out.end_ns, q.t_ns);
    out.points.push_back(q);
  }
  out.rings = scan.height > 1 ? scan.height : 16;
  return out;
}

/// What a session's Process() calls reported, added up.
struct UpdateCounts {
  int windows = 0, restarted = 0, reset = 0, new_segment = 0, loop_applied = 0, offsets_settled = 0;
  size_t final_poses = 0;  ///< poses reported final (after a restart, the second run's again)
  void Add(const estimator::Session::Update& u) {
    windows += u.windows;
    restarted += u.restarted;
    reset += u.reset;
    new_segment += u.new_segment;
    loop_applied += u.loop_applied;
    offsets_settled += u.offsets_settled;
    final_poses += u.final_poses.size();
  }
};

/// Feeds the simulator's measurements, in recording order, to the estimator (collecting its final
/// poses) or to a session (which writes them).
class Feeder : public sim::SimSink {
 public:
  Feeder(estimator::Estimator* est, int64_t base) : est_(est), base_(base) {}
  Feeder(estimator::Session* session, int64_t base) : session_(session), base_(base) {}
  void Imu(const sim::ImuSample& s, int64_t stamp_ns, int64_t) override {
    const ImuSample sample{stamp_ns, s.gyro, s.accel};  // base + t + the injected clock offset
    if (session_) session_->AddImu(sample); else est_->AddImu(sample);
    Drain();
  }
  void Lidar(const sim::LidarScan& scan, int64_t, int64_t) override {
    const LidarScan out = ToLidarScan(scan, base_);
    if (session_) session_->AddScan(out); else est_->AddScan(out);
    Drain();
  }
  void Image(const sim::ImageFrame& f, int64_t stamp_ns, int64_t) override {
    if (!images) return;
    const clic::Image image{stamp_ns, f.width, f.height, f.pixels, {}};
    if (session_) session_->AddImage(image); else est_->AddImage(image);
    Drain();
  }
  void Prism(const Eigen::Vector3d&, int64_t, int64_t) override {}
  void Drain() {
    if (session_) {
      updates.Add(session_->Process());
      return;
    }
    if (est_->Process() == 0) return;
    for (const auto& p : est_->TakeFinalPoses()) poses.push_back(p);
  }
  std::vector<spline::TimedPose> poses;
  UpdateCounts updates;  ///< with a session
  bool images = false;  ///< pass the camera's images on (CLIC)

 private:
  estimator::Estimator* est_ = nullptr;
  estimator::Session* session_ = nullptr;
  int64_t base_;
};

/// APE RMSE (m) after SE(3) alignment (Umeyama, no scale) against the ground-truth spline.
inline double Ape(const std::vector<spline::TimedPose>& est, const spline::CubicTrajectory& truth, int64_t base) {
  Eigen::Matrix3Xd a(3, est.size()), b(3, est.size());
  for (size_t i = 0; i < est.size(); ++i) {
    a.col(i) = est[i].p_w_b;
    b.col(i) = truth.PoseAt(est[i].t_ns - base)->p_w_b;
  }
  const Eigen::Matrix4d T = Eigen::umeyama(a, b, false);
  const Eigen::Matrix3Xd aligned = (T.topLeftCorner<3, 3>() * a).colwise() + T.topRightCorner<3, 1>();
  return std::sqrt((aligned - b).colwise().squaredNorm().mean());
}

}  // namespace clic::test
