#pragma once
/// The continuous-time trajectory of the IMU body in the world frame: a split representation of an
/// SO(3) spline and an R^3 spline of order N on one uniform knot grid (paper Sec. III, [41]).
///
/// Knot grid: knot i sits at KnotTimeNs(i) = start_ns + i * dt_ns. Segment s covers
/// [start_ns + s dt, start_ns + (s+1) dt) and is controlled by knots s .. s+N-1, so a spline with K
/// knots answers queries in [MinTimeNs(), MaxTimeNs()] = [start_ns, start_ns + (K-N+1) dt].
/// Every query returns std::nullopt outside that range (never reads out of bounds).
/// Knots live in std::deque: their addresses stay valid while knots are pushed (Ceres keeps pointers).
#include <deque>
#include <optional>

#include "clic/common/assert.h"
#include "clic/common/time.h"
#include "clic/spline/rd_segment.h"
#include "clic/spline/so3_segment.h"

namespace clic::spline {

/// A time expressed as a segment and a normalized position u in [0, 1] within it.
struct SegmentPosition {
  int64_t segment = 0;
  double u = 0.0;
};

struct Pose {
  Eigen::Quaterniond q_w_b = Eigen::Quaterniond::Identity();
  Eigen::Vector3d p_w_b = Eigen::Vector3d::Zero();
};

template <int N>
class Trajectory {
 public:
  static constexpr int kOrder = N;
  using RdJac = RdJacobian<N, double>;
  using So3Jac = So3Jacobian<N, double>;

  /// dt_ns > 0: knot spacing; start_ns: time of knot 0 and start of the valid range.
  Trajectory(int64_t dt_ns, int64_t start_ns) : dt_ns_(dt_ns), start_ns_(start_ns) {
    CLIC_ASSERT(dt_ns > 0, "knot spacing must be positive");
  }

  int64_t DtNs() const { return dt_ns_; }
  double Dt() const { return static_cast<double>(dt_ns_) * 1e-9; }
  int64_t StartNs() const { return start_ns_; }
  size_t NumKnots() const { return rot_.size(); }
  /// True once there are at least N knots, i.e. some time can be queried.
  bool Valid() const { return NumKnots() >= static_cast<size_t>(N); }
  int64_t MinTimeNs() const { return start_ns_; }
  /// End of the valid range (inclusive); equals MinTimeNs() - dt when there are fewer than N knots.
  int64_t MaxTimeNs() const {
    return start_ns_ + (static_cast<int64_t>(NumKnots()) - N + 1) * dt_ns_;
  }
  int64_t KnotTimeNs(int64_t i) const { return start_ns_ + i * dt_ns_; }

  /// Extension by pushing knots at the end.
  void PushKnot(const Eigen::Quaterniond& q, const Eigen::Vector3d& p) {
    rot_.push_back(q.normalized());
    pos_.push_back(p);
  }
  /// Pushes copies of the last knot (or of the given pose if empty) until t_ns is in range.
  void ExtendTo(int64_t t_ns, const Pose& initial = Pose()) {
    while (!Valid() || MaxTimeNs() < t_ns) {
      if (rot_.empty()) {
        PushKnot(initial.q_w_b, initial.p_w_b);
      } else {
        PushKnot(rot_.back(), pos_.back());
      }
    }
  }

  const Eigen::Quaterniond& RotationKnot(int64_t i) const { return rot_[CheckedIndex(i)]; }
  const Eigen::Vector3d& PositionKnot(int64_t i) const { return pos_[CheckedIndex(i)]; }
  Eigen::Quaterniond& RotationKnot(int64_t i) { return rot_[CheckedIndex(i)]; }
  Eigen::Vector3d& PositionKnot(int64_t i) { return pos_[CheckedIndex(i)]; }

  /// Segment and u of t_ns + offset_s; nullopt outside [MinTimeNs, MaxTimeNs]. The offset is
  /// added in double nanoseconds relative to start_ns, so it keeps sub-ns resolution.
  std::optional<SegmentPosition> Locate(int64_t t_ns, double offset_s = 0.0) const {
    if (!Valid()) return std::nullopt;
    const double rel_ns = static_cast<double>(t_ns - start_ns_) + offset_s * 1e9;
    const double max_rel_ns = static_cast<double>(MaxTimeNs() - start_ns_);
    if (!(rel_ns >= 0.0 && rel_ns <= max_rel_ns)) return std::nullopt;  // also rejects NaN
    const double dt = static_cast<double>(dt_ns_);
    const int64_t num_segments = static_cast<int64_t>(NumKnots()) - N + 1;
    SegmentPosition sp;
    sp.segment = std::min(static_cast<int64_t>(rel_ns / dt), num_segments - 1);
    sp.u = std::min(1.0, (rel_ns - static_cast<double>(sp.segment) * dt) / dt);
    return sp;
  }

  /// Inclusive index range [first, last] of the control points that affect time t_ns.
  std::optional<std::pair<int64_t, int64_t>> ControlPointRange(int64_t t_ns) const {
    const auto sp = Locate(t_ns);
    if (!sp) return std::nullopt;
    return std::make_pair(sp->segment, sp->segment + N - 1);
  }

  /// Evaluators of the segment containing a located time (for several queries at one time).
  So3Segment<N> RotationSegment(const SegmentPosition& sp) const {
    const double* ptr[N];
    for (int m = 0; m < N; ++m) ptr[m] = rot_[CheckedIndex(sp.segment + m)].coeffs().data();
    return So3Segment<N>(ptr, sp.u, InvDt());
  }
  RdSegment<N> PositionSegment(const SegmentPosition& sp) const {
    const double* ptr[N];
    for (int m = 0; m < N; ++m) ptr[m] = pos_[CheckedIndex(sp.segment + m)].data();
    return RdSegment<N>(ptr, sp.u, InvDt());
  }

  /// R_w_b(t) with optional Jacobian (right perturbation) w.r.t. the N rotation knots.
  std::optional<Eigen::Quaterniond> Rotation(int64_t t_ns, So3Jac* J = nullptr) const {
    return QuerySo3(t_ns, J, [](const So3Segment<N>& s, So3Jac* j) { return s.Rotation(j); });
  }
  /// Body angular velocity w_b(t) = R^T dR/dt (rad/s).
  std::optional<Eigen::Vector3d> AngularVelocity(int64_t t_ns, So3Jac* J = nullptr) const {
    return QuerySo3(t_ns, J, [](const So3Segment<N>& s, So3Jac* j) { return s.AngularVelocity(j); });
  }
  /// Body angular acceleration dw_b/dt (rad/s^2).
  std::optional<Eigen::Vector3d> AngularAcceleration(int64_t t_ns, So3Jac* J = nullptr) const {
    return QuerySo3(t_ns, J,
                    [](const So3Segment<N>& s, So3Jac* j) { return s.AngularAcceleration(j); });
  }
  /// p_w_b(t) and its world-frame time derivatives (k = 1 velocity, 2 acceleration, 3 jerk).
  std::optional<Eigen::Vector3d> Position(int64_t t_ns, RdJac* J = nullptr) const {
    return QueryRd(t_ns, 0, J);
  }
  std::optional<Eigen::Vector3d> Velocity(int64_t t_ns, RdJac* J = nullptr) const {
    return QueryRd(t_ns, 1, J);
  }
  std::optional<Eigen::Vector3d> Acceleration(int64_t t_ns, RdJac* J = nullptr) const {
    return QueryRd(t_ns, 2, J);
  }
  std::optional<Eigen::Vector3d> Jerk(int64_t t_ns, RdJac* J = nullptr) const {
    return QueryRd(t_ns, 3, J);
  }
  std::optional<Pose> PoseAt(int64_t t_ns) const {
    const auto sp = Locate(t_ns);
    if (!sp) return std::nullopt;
    Pose pose;
    pose.q_w_b = RotationSegment(*sp).Rotation();
    pose.p_w_b = PositionSegment(*sp).Position();
    return pose;
  }

 private:
  double InvDt() const { return 1e9 / static_cast<double>(dt_ns_); }
  size_t CheckedIndex(int64_t i) const {
    CLIC_ASSERT(i >= 0 && static_cast<size_t>(i) < rot_.size(), "knot index out of range");
    return static_cast<size_t>(i);
  }

  template <typename F>
  auto QuerySo3(int64_t t_ns, So3Jac* J, F&& f) const
      -> std::optional<decltype(f(std::declval<So3Segment<N>>(), J))> {
    const auto sp = Locate(t_ns);
    if (!sp) return std::nullopt;
    if (J) J->start_index = sp->segment;
    return f(RotationSegment(*sp), J);
  }
  std::optional<Eigen::Vector3d> QueryRd(int64_t t_ns, int k, RdJac* J) const {
    const auto sp = Locate(t_ns);
    if (!sp) return std::nullopt;
    if (J) J->start_index = sp->segment;
    return PositionSegment(*sp).Evaluate(k, J);
  }

  int64_t dt_ns_;
  int64_t start_ns_;
  std::deque<Eigen::Quaterniond> rot_;
  std::deque<Eigen::Vector3d> pos_;
};

using CubicTrajectory = Trajectory<4>;

}  // namespace clic::spline
