// Estimator: one window -- new control points (Fig. 5), association, Levenberg-Marquardt,
// marginalization (Eq. 22-24).
#include <ceres/ceres.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <set>
#include <sstream>

#include "clic/factor/imu_factor.h"
#include "clic/factor/lidar_factor.h"
#include "clic/factor/pose_factors.h"
#include "clic/factor/so3_manifold.h"
#include "window.h"
#include "clic/common/imu_integration.h"

namespace clic::estimator {
namespace {

/// The SO(3) manifold of every quaternion block (stateless, shared by the problems).
ceres::Manifold* So3() {
  static So3Manifold manifold;
  return &manifold;
}

using Clock = std::chrono::steady_clock;

/// Velocity noise of the zero-velocity factors while the sensor stands still after its
/// initialization (m/s).
constexpr double kStillSigma = 0.005;
constexpr double kMinGyroBiasSigma = 1e-4;  // rad/s
constexpr double kSeedVelocitySigma = 0.2;   // m/s
constexpr double kSeedGyroBiasSigma = 0.005;  // rad/s
/// The constant-velocity model across an IMU gap (m/s, rad/s).
constexpr double kGapVelocitySigma = 0.3;
constexpr double kGapRateSigma = 0.3;
/// Windows in a row whose solve failed: diverged.
/// A window estimates the time offsets only if its IMU factors tell t_I to 0.3 ms or better
/// (information 1e7 s^-2). Measured per window: standing still 1e5-2e6 (the spline fitting the
/// IMU's noise, whatever its density), a hand-held walk 1e7-1e9, our smooth drone and vehicle
/// 2e5-1e6 (their offsets are held: a window there cannot tell them).
constexpr double kMinTimeOffsetInformation = 1e7;


ceres::LinearSolverType ParseSolver(const std::string& name) {
  if (name == "dense_qr") return ceres::DENSE_QR;
  if (name == "dense_schur") return ceres::DENSE_SCHUR;
  if (name == "sparse_normal_cholesky") return ceres::SPARSE_NORMAL_CHOLESKY;
  return ceres::DENSE_NORMAL_CHOLESKY;
}

}  // namespace

void Estimator::Solve(int64_t w) {
  Window win;
  win.index = w;
  win.begin_ns = WindowStart(w);
  win.end_ns = WindowStart(w + 1);
  win.first_knot = w * o_.eta;
  win.last_knot = w * o_.eta + o_.eta + factor::kOrder - 2;  // eta + k - 1 control points (Eq. 26)
  if (w > 0) biases_.AddNext();  // the new window's bias starts at the previous one
  win.imu_time_offset_start = imu_time_offset_;
  win.camera_time_offset_start = cam_.time_offset;
  CollectMeasurements(&win);
  auto t = Clock::now();
  ExtendAndInitialize(w, &win);
  win.estimates_offsets = offsets_.Estimates(win.begin_ns) && TimeOffsetInformation(win) >= kMinTimeOffsetInformation;
  timing_.stage_s["trajectory_update"] += SecondsSince(t);
  if (camera_) {
    t = Clock::now();
    if (o_.opt_time_offset) {
      AlignCameraTimeOffset(&win);
      // t_C may have moved: every frame now before the window's end must be in, on the front
      // end's thread too (else the frames the window takes depend on the thread's progress).
      AwaitFrames(win.end_ns);
    }
    visual_->AddToWindow(&front_end_->Waiting(), &win);
    timing_.stage_s["visual_update"] += SecondsSince(t);
  }
  // While t_I converges, the associations made on the trajectory of the old offset hold it back: a
  // second round after the first solve (measured from 20 ms off: below 1 ms after 1.8 s instead of
  // 2.8 s), only until it has settled.
  int rounds = std::max(1, o_.solver.association_rounds);
  if (win.estimates_offsets && !offsets_.ImuSettled()) rounds = std::max(rounds, 2);
  for (int round = 0; round < rounds; ++round) {
    t = Clock::now();
    Associate(&win);
    timing_.stage_s["local_map"] += SecondsSince(t);
    t = Clock::now();
    Optimize(&win, o_.solver.max_iterations);
    timing_.stage_s["trajectory_update"] += SecondsSince(t);
  }
  // A diverged window changes nothing more: no smoothing of the knots before it, no prior, no
  // map, no poses (the Session starts over).
  CheckHealth(win);
  if (health_.Diverged()) return;
  degeneracy_.Update(win.localizability, win.begin_ns, win.end_ns, grid_.t0_ns, &timing_);
  UpdateImuNoise(win);
  t = Clock::now();
  Smooth();
  timing_.stage_s["prior_update"] += SecondsSince(t);
  if (camera_) {
    t = Clock::now();
    visual_->RemoveOutliersAndSlide(&win);
    timing_.stage_s["visual_update"] += SecondsSince(t);
  }
  t = Clock::now();
  Marginalize(&win);
  timing_.stage_s["prior_update"] += SecondsSince(t);
  t = Clock::now();
  // Knots marginalized before the oldest conditional no longer move: segments up to there are final.
  const int64_t map_ns = grid_.t0_ns + ((w + 1) * o_.eta - (factor::kOrder - 1)) * grid_.dt_ns;
  output_.MarkFinal(map_ns - static_cast<int64_t>(smoothing_.size()) * o_.eta * grid_.dt_ns);
  UpdateMap(map_ns);
  timing_.stage_s["local_map"] += SecondsSince(t);
  while (!imu_.Samples().empty() && ImuTime(imu_.Samples().front().t_ns) < win.end_ns) imu_.Samples().pop_front();
  if (o_.opt_time_offset) {
    offsets_.Record(win.index, win.begin_ns, win.end_ns, grid_.t0_ns, win.estimates_offsets, imu_time_offset_,
                    cam_.time_offset, &timing_);
  }
  timing_.windows++;
  timing_.lidar_factors += win.num_associated;
  timing_.dynamic_window_points += win.num_in_free_space;
  timing_.imu_factors += static_cast<int64_t>(win.imu.size());
}

void Estimator::CollectMeasurements(Window* win) {
  for (const ImuSample& s : imu_.Samples()) {
    const int64_t t = ImuTime(s.t_ns);
    if (t >= win->begin_ns && t < win->end_ns) win->imu.push_back(s);
  }
  lidar_.Take(win->begin_ns, win->end_ns, &win->points);
  if (static_cast<int>(win->points.size()) > o_.max_points_per_window) {
    std::vector<std::pair<int, LidarPoint>> kept;
    const double stride = static_cast<double>(win->points.size()) / o_.max_points_per_window;
    for (int k = 0; k < o_.max_points_per_window; ++k) kept.push_back(win->points[static_cast<size_t>(k * stride)]);
    win->points.swap(kept);
  }
}

double Estimator::TimeOffsetInformation(const Window& win) const {
  double info = 0.0;
  for (size_t i = 0; i < win.num_imu_factors; ++i) {
    const auto& r = win.fixed[i];
    double residual[6], d_t[6];
    double* jacobians[factor::ImuFactor::kNumBlocks] = {};
    jacobians[factor::ImuFactor::kTimeOffsetBlock] = d_t;
    if (!r.cost->Evaluate(r.blocks.data(), residual, jacobians)) continue;
    for (double d : d_t) info += d * d;
  }
  return info;
}

void Estimator::UpdateImuNoise(const Window& win) {
  std::vector<Eigen::Vector3d> gyro, accel;
  for (size_t i = 0; i < win.num_imu_factors; ++i) {
    const auto& r = win.fixed[i];
    Eigen::Matrix<double, 6, 1> e;
    if (!r.cost->Evaluate(r.blocks.data(), e.data(), nullptr)) continue;
    gyro.push_back(win.imu_noise.gyro_sigma * e.head<3>());
    accel.push_back(win.imu_noise.accel_sigma * e.tail<3>());
  }
  imu_noise_.Update(gyro, accel, NsToSec(grid_.window_ns));
  timing_.imu_gyro_scale_sum += imu_noise_.GyroScale();
  timing_.imu_accel_scale_sum += imu_noise_.AccelScale();
  timing_.imu_gyro_scale_max = std::max(timing_.imu_gyro_scale_max, imu_noise_.GyroScale());
  timing_.imu_accel_scale_max = std::max(timing_.imu_accel_scale_max, imu_noise_.AccelScale());
}

void Estimator::CheckHealth(const Window& win) {
  HealthMonitor::WindowReport r;
  r.begin_ns = win.begin_ns;
  r.end_ns = win.end_ns;
  r.solver_failed = win.solver_failed;
  r.solver_message = win.solver_message;
  r.exteroceptive = !win.points.empty() || !win.visual.empty() || !win.persistent.empty();
  r.map_empty = mapper_.Map().Empty();
  r.num_points = win.points.size();
  r.num_associated = win.num_associated;
  const auto pose = trajectory_->PoseAt(win.end_ns);
  const auto v = trajectory_->Velocity(win.end_ns);
  r.finite_state = pose && v && pose->p_w_b.allFinite() && pose->q_w_b.coeffs().allFinite() && v->allFinite();
  WindowState& s = r.state;
  s.t_ns = win.end_ns;
  if (pose) {
    s.q_w_i = pose->q_w_b;
    s.p_w_i = pose->p_w_b;
  }
  if (v) s.v_w = *v;
  const Bias& b = BiasOf(win.index);
  s.gyro_bias = b.gyro;
  s.accel_bias = b.accel;
  s.gravity_tilt = gravity_tilt_;
  r.lidar_last_ns = lidar_.LastEnds();
  if (camera_) {
    const int64_t newest = front_end_->NewestStamp();
    r.camera_last_ns = newest == std::numeric_limits<int64_t>::min() ? newest : ImageTime(newest);
  }
  health_.Check(r, &timing_);
}

void Estimator::ExtendAndInitialize(int64_t w, Window* win) {
  spline::CubicTrajectory& traj = *trajectory_;
  const int64_t first_new = static_cast<int64_t>(traj.NumKnots());
  while (static_cast<int64_t>(traj.NumKnots()) <= win->last_knot) {
    if (traj.NumKnots() == 0) traj.PushKnot(init_->q_w_i, init_->p_w_i);
    else traj.PushKnot(traj.RotationKnot(traj.NumKnots() - 1), traj.PositionKnot(traj.NumKnots() - 1));
  }
  AddImuFactors(w, win);
  // An IMU gap (fewer than half the window's samples): nothing but the LiDAR (and camera) holds
  // the new control points; a weak constant-velocity model bridges it.
  if (static_cast<double>(win->imu.size()) < 0.5 * NsToSec(grid_.window_ns) * o_.imu.rate_hz && w > 0) BridgeImuGap(win);
  if (StillStanding(*win)) HoldStill(win);
  const size_t num_imu = win->fixed.size();
  Bias& bias = BiasOf(w);
  if (w > 0) {
    Bias& prev = BiasOf(w - 1);
    win->owned.push_back(std::make_unique<factor::BiasRandomWalkFactor>(o_.imu.gyro_walk, o_.imu.accel_walk,
                                                                        NsToSec(grid_.window_ns)));
    win->fixed.push_back({win->owned.back().get(), nullptr,
                          factor::BiasRandomWalkFactor::Blocks(prev.gyro.data(), prev.accel.data(), bias.gyro.data(),
                                                               bias.accel.data())});
  } else {
    AnchorFirstWindow(win);
  }
  if (prior_) win->fixed.push_back({prior_.get(), nullptr, prior_->Addresses()});
  if (first_new > win->last_knot) return;
  InitializeNewKnots(w, first_new, num_imu, win);
}

void Estimator::AddImuFactors(int64_t w, Window* win) {
  spline::CubicTrajectory& traj = *trajectory_;
  const double dt = static_cast<double>(grid_.dt_ns);
  const Eigen::Vector3d g0(0.0, 0.0, -o_.imu.gravity);
  const factor::ImuNoise noise = imu_noise_.Current();
  win->imu_noise = noise;
  Bias& bias = BiasOf(w);
  for (const ImuSample& s : win->imu) {
    // On the knot grid at the sample's time (stamp + t_I); the factor adds t_I to the stamp itself.
    const auto sp = traj.Locate(ImuTime(s.t_ns));
    const factor::SplineTime time{sp->segment, static_cast<double>(s.t_ns - traj.KnotTimeNs(sp->segment))};
    win->owned.push_back(std::make_unique<factor::ImuFactor>(time, dt, s.gyro, s.accel, g0, noise));
    win->fixed.push_back({win->owned.back().get(), nullptr,
                          factor::ImuFactor::Blocks(traj, sp->segment, bias.gyro.data(), bias.accel.data(),
                                                    &imu_time_offset_, gravity_tilt_.data())});
  }
  win->num_imu_factors = win->fixed.size();
}

void Estimator::BridgeImuGap(Window* win) {
  // At the start, the middle and the end of each segment (measured: without it, or at the middles
  // alone, the end knot of a window in a 0.3 s gap went off to 17-1000 m/s).
  spline::CubicTrajectory& traj = *trajectory_;
  const double inv_dt = InvKnotDt();
  const Eigen::Vector3d v0 = *traj.Velocity(win->begin_ns), w0 = *traj.AngularVelocity(win->begin_ns);
  for (int64_t seg = std::max<int64_t>(0, win->first_knot); factor::LastKnot(seg) <= win->last_knot; ++seg) {
    for (const double u : {0.0, 0.5, 1.0}) {  // also at the end: only the last knot holds it
      win->owned.push_back(std::make_unique<factor::VelocityFactor>(v0, u, inv_dt, kGapVelocitySigma));
      win->fixed.push_back({win->owned.back().get(), nullptr, factor::VelocityFactor::Blocks(traj, seg)});
      win->owned.push_back(std::make_unique<factor::AngularVelocityFactor>(w0, u, inv_dt, kGapRateSigma));
      win->fixed.push_back({win->owned.back().get(), nullptr, factor::AngularVelocityFactor::Blocks(traj, seg)});
    }
  }
}

void Estimator::HoldStill(Window* win) {
  spline::CubicTrajectory& traj = *trajectory_;
  const double inv_dt = InvKnotDt();
  ++timing_.still_windows;
  for (int64_t seg = std::max<int64_t>(0, win->first_knot); factor::LastKnot(seg) <= win->last_knot; ++seg) {
    win->owned.push_back(std::make_unique<factor::VelocityFactor>(Eigen::Vector3d::Zero(), 0.5, inv_dt, kStillSigma));
    win->fixed.push_back({win->owned.back().get(), nullptr, factor::VelocityFactor::Blocks(traj, seg)});
  }
}

void Estimator::AnchorFirstWindow(Window* win) {
  spline::CubicTrajectory& traj = *trajectory_;
  const double inv_dt = InvKnotDt();
  Bias& bias = BiasOf(0);
  // Anchors of the first window: the initial pose (gauge: position and yaw; with the gravity
  // estimated, the world keeps the initial attitude and the gravity tilts instead), standing
  // still, the initial biases and the gravity's tilt.
  // A re-initialization (seeded) starts in motion: its velocity is known to kSeedVelocitySigma,
  // its gyro bias to kSeedGyroBiasSigma (the last healthy estimates, propagated).
  win->owned.push_back(std::make_unique<factor::AbsolutePoseFactor>(init_->q_w_i, init_->p_w_i, 0.0, inv_dt,
                                                                    1e3 * factor::Matrix6d::Identity()));
  win->fixed.push_back({win->owned.back().get(), nullptr, factor::AbsolutePoseFactor::Blocks(traj, 0)});
  win->owned.push_back(std::make_unique<factor::VelocityFactor>(init_->v_w, 0.0, inv_dt,
                                                                init_->seeded ? kSeedVelocitySigma : 0.01));
  win->fixed.push_back({win->owned.back().get(), nullptr, factor::VelocityFactor::Blocks(traj, 0)});
  const bool tilt = EstimatesGravity();
  Eigen::VectorXd sigma(tilt ? 8 : 6);
  // The gyro bias is the static period's mean rate, known to its standard error (floored: an
  // axis that happened to be quiet); a looser prior lets the yaw-rate bias, which only the
  // camera observes, wander. The accelerometer bias across gravity is what a tilt hides.
  const double n = std::max(1, init_->samples);
  sigma.head<6>() << (init_->seeded ? Eigen::Vector3d::Constant(kSeedGyroBiasSigma)
                                    : Eigen::Vector3d((init_->gyro_std / std::sqrt(n)).cwiseMax(kMinGyroBiasSigma))),
      Eigen::Vector3d::Constant(0.2);
  std::vector<factor::PriorBlock> pb = {{bias.gyro.data(), factor::BlockKind::kEuclidean, 3, {bias.gyro.x(), bias.gyro.y(), bias.gyro.z()}},
                                        {bias.accel.data(), factor::BlockKind::kEuclidean, 3, {init_->accel_bias.x(), init_->accel_bias.y(), init_->accel_bias.z()}}};
  if (tilt) {
    sigma.tail<2>().setConstant(o_.gravity_tilt_sigma);
    pb.push_back({gravity_tilt_.data(), factor::BlockKind::kEuclidean, 2, {init_->gravity_tilt.x(), init_->gravity_tilt.y()}});
  }
  if (o_.opt_time_offset && o_.time_offset_prior_sigma_s > 0.0) {  // offsets known from a first run
    std::vector<double*> offsets = {&imu_time_offset_};
    if (camera_) offsets.push_back(&cam_.time_offset);
    for (double* x : offsets) {
      sigma.conservativeResize(sigma.size() + 1);
      sigma(sigma.size() - 1) = o_.time_offset_prior_sigma_s;
      pb.push_back({x, factor::BlockKind::kEuclidean, 1, {*x}});
    }
  }
  win->owned.push_back(std::make_unique<factor::PriorFactor>(pb, Eigen::MatrixXd(sigma.cwiseInverse().asDiagonal()),
                                                             Eigen::VectorXd::Zero(sigma.size())));
  win->fixed.push_back({win->owned.back().get(), nullptr, static_cast<factor::PriorFactor*>(win->owned.back().get())->Addresses()});
}

void Estimator::InitializeNewKnots(int64_t w, int64_t first_new, size_t num_imu, Window* win) {
  spline::CubicTrajectory& traj = *trajectory_;
  const double inv_dt = InvKnotDt();
  const Eigen::Vector3d g = Gravity();
  Bias& bias = BiasOf(w);
  // Fig. 5: only the new control points move, under the IMU factors and the velocity that the
  // IMU integrates to at the window's end.
  const auto start = traj.PoseAt(win->begin_ns);
  const Eigen::Vector3d v_start = w == 0 ? init_->v_w : *traj.Velocity(win->begin_ns);
  ImuKinematics x;  // (the position does not enter)
  x.t_ns = win->begin_ns;
  x.q_w_i = start->q_w_b;
  x.v_w = v_start;
  IntegrateImu(win->imu, win->end_ns, ImuBiases{bias.gyro, bias.accel}, g, SecToNs(imu_time_offset_), &x, true);
  const Eigen::Vector3d v_end = x.v_w;
  const int64_t last_segment = win->last_knot - (factor::kOrder - 1);
  win->owned.push_back(std::make_unique<factor::VelocityFactor>(v_end, 1.0, inv_dt, o_.init_velocity_sigma));
  Window init;
  init.first_knot = win->first_knot;
  init.last_knot = win->last_knot;
  init.fixed.assign(win->fixed.begin(), win->fixed.begin() + static_cast<long>(num_imu));
  if (w == 0) init.fixed.insert(init.fixed.end(), win->fixed.begin() + static_cast<long>(num_imu), win->fixed.end());
  init.fixed.push_back({win->owned.back().get(), nullptr, factor::VelocityFactor::Blocks(traj, last_segment)});
  ceres::Problem::Options po;
  po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  for (const auto& r : init.fixed) {
    problem.AddResidualBlock(const_cast<ceres::CostFunction*>(r.cost), nullptr, r.blocks);
  }
  for (int64_t k = std::max<int64_t>(0, win->first_knot); k <= win->last_knot; ++k) {
    double* q = traj.RotationKnot(k).coeffs().data();
    double* p = traj.PositionKnot(k).data();
    if (!problem.HasParameterBlock(q)) continue;
    problem.SetManifold(q, So3());
    if (k < first_new) {
      problem.SetParameterBlockConstant(q);
      problem.SetParameterBlockConstant(p);
    }
  }
  for (double* b : {bias.gyro.data(), bias.accel.data(), &imu_time_offset_, gravity_tilt_.data()}) {
    if (problem.HasParameterBlock(b)) problem.SetParameterBlockConstant(b);
  }
  if (w > 0 && problem.HasParameterBlock(BiasOf(w - 1).gyro.data())) {
    problem.SetParameterBlockConstant(BiasOf(w - 1).gyro.data());
    problem.SetParameterBlockConstant(BiasOf(w - 1).accel.data());
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ParseSolver(o_.solver.linear_solver);
  so.max_num_iterations = 4;
  so.num_threads = o_.solver.threads;
  so.initial_trust_region_radius = o_.solver.initial_trust_region_radius;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
}

bool Estimator::StillStanding(const Window& win) {
  if (!still_ || !(o_.init.motion_sigmas > 0.0) || win.imu.empty()) return false;
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero(), accel = Eigen::Vector3d::Zero();
  for (const ImuSample& s : win.imu) {
    gyro += s.gyro;
    accel += s.accel;
  }
  const double n = static_cast<double>(win.imu.size());
  const double k = o_.init.motion_sigmas / std::sqrt(n);  // standard error of a window's mean
  const Eigen::Array3d dg = (gyro / n - init_->gyro_bias).cwiseAbs().array();
  const Eigen::Array3d da = (accel / n - init_->accel_mean).cwiseAbs().array();
  // Floors: an axis that happened to be quiet in the static period must not flag every window.
  const Eigen::Array3d sg = init_->gyro_std.array().max(1e-4), sa = init_->accel_std.array().max(1e-3);
  if ((dg > k * sg).any() || (da > k * sa).any()) {
    still_ = false;
    offsets_.MotionStarted(win.begin_ns);
    log_.Info("first motion at ", NsToSec(win.begin_ns - grid_.t0_ns), " s after the initialization");
  }
  return still_;
}

namespace {
/// Planes within about 73 degrees of parallel to a degenerate direction are remapped (RemoveAxes).
constexpr double kRemapMaxCos = 0.3;
}  // namespace

void Estimator::Associate(Window* win) const {
  const spline::CubicTrajectory& traj = *trajectory_;
  win->lidar.clear();
  win->lidar_owned.clear();
  win->num_associated = 0;
  win->num_in_free_space = 0;
  const lidar::LocalMap& map = mapper_.Map();
  if (map.Empty()) return;
  const double inv_dt = InvKnotDt();
  // Each point with its plane and world position, in the order of the window's points.
  struct Match {
    std::pair<int, int64_t> key;  ///< (LiDAR, segment)
    factor::LidarSegmentFactor::Point point;
    Eigen::Vector3d p_w;
  };
  std::vector<Match> matches;
  lidar::PlaneInformation information;
  // Outside degenerate spans the next neighbours check each plane (map.check_neighbors: leaves
  // fit chance planes); inside them the few structures along the axis are small faces whose next
  // neighbours lie on the faces beside them (in the LVI tunnel the check doubled CLIO's drift).
  const bool check_neighbors = !degeneracy_.InSpan();
  for (const auto& [lidar, pt] : win->points) {
    const auto sp = traj.Locate(pt.t_ns);
    if (!sp) continue;
    const Eigen::Quaterniond q = traj.RotationSegment(*sp).Rotation();
    const Eigen::Vector3d p = traj.PositionSegment(*sp).Position();
    const Eigen::Vector3d p_l = pt.p.cast<double>();
    const Eigen::Vector3d p_w = p + q * (extrinsics_[lidar].q * p_l + extrinsics_[lidar].t);
    const auto plane = map.FindPlane(p_w, check_neighbors);
    if (!plane) continue;
    if (mapper_.InFreeSpace(p_w)) {  // a moving object's point: not the map's surface
      ++win->num_in_free_space;
      continue;
    }
    matches.push_back({{lidar, sp->segment}, {p_l, plane->normal, plane->d, sp->u}, p_w});
    information.Add(p_w - p, plane->normal);
  }
  win->num_associated = static_cast<int64_t>(matches.size());
  win->localizability = information.Analyze();
  // Degenerate: the planes nearly parallel to the weak direction say nothing along it. One
  // direction only (a tunnel, a corridor): on the open field, whose whole ground plane is
  // degenerate, remapping both left CLIC as it was (APE over three seeds 0.0743 -> 0.0758 m) and
  // CLIO far worse (5.7 -> 39.9 m on seed 1).
  if (o_.degenerate_remap && win->localizability.points >= o_.health.min_points) {
    const auto axes = lidar::DegenerateTranslations(win->localizability, o_.health.degenerate_ratio);
    if (axes.cols() == 1) {
      for (Match& m : matches) {
        const lidar::Plane remapped = lidar::RemoveAxes({m.point.normal_w, m.point.d_w}, m.p_w, axes, kRemapMaxCos);
        m.point.normal_w = remapped.normal;
        m.point.d_w = remapped.d;
      }
    }
  }
  // Points grouped by (LiDAR, segment): one residual block per group.
  std::map<std::pair<int, int64_t>, std::vector<factor::LidarSegmentFactor::Point>> groups;
  for (const Match& m : matches) groups[m.key].push_back(m.point);
  for (auto& [key, points] : groups) {
    const auto [lidar, segment] = key;
    win->lidar_owned.push_back(std::make_unique<factor::LidarSegmentFactor>(std::move(points), inv_dt, o_.point_sigma,
                                                                            o_.lidar_loss));
    win->lidar.push_back({win->lidar_owned.back().get(), nullptr,  // the loss is inside
                          factor::LidarSegmentFactor::Blocks(const_cast<spline::CubicTrajectory&>(traj), segment,
                                                             const_cast<double*>(extrinsics_[lidar].q.coeffs().data()),
                                                             const_cast<double*>(extrinsics_[lidar].t.data()))});
  }
}

void Estimator::Optimize(Window* win, int max_iterations) {
  // Held: the time offsets clamped at their step after the first solve (below).
  std::set<const double*> held;
  for (int attempt = 0; attempt < 2; ++attempt) {
    // Ceres fails a solve whose initial state does not evaluate: a reprojection factor whose
    // landmark cannot be projected into its frame there is dropped first (DropUnprojectable).
    if (camera_) visual_->DropUnprojectable(win);
    ceres::Problem::Options po;
    po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    BuildProblem(*win, held, &problem);
    ceres::Solver::Options so;
    so.linear_solver_type = ParseSolver(o_.solver.linear_solver);
    so.max_num_iterations = max_iterations;
    so.num_threads = o_.solver.threads;
    so.initial_trust_region_radius = o_.solver.initial_trust_region_radius;
    so.function_tolerance = o_.solver.function_tolerance;
    // A step that moves a landmark out of a camera's projectable region does not evaluate: Ceres
    // rejects it (an infinite cost) and shrinks the trust region, as it should, without a
    // warning on the console each time (a failed solve is reported by CheckHealth).
    so.logging_type = ceres::SILENT;
    // With bounds (the inverse distances') Ceres runs a projected line search after every step, a
    // second evaluation of the problem with its gradient; the step is clamped to the bounds anyway.
    so.max_num_line_search_step_size_iterations = 0;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    win->solver_iterations += static_cast<int>(summary.iterations.size());
    timing_.solver_iterations += static_cast<int64_t>(summary.iterations.size()) - 1;
    timing_.solves += 1;
    timing_.unconverged += summary.termination_type == ceres::NO_CONVERGENCE;
    if (summary.termination_type == ceres::FAILURE || !summary.IsSolutionUsable()) {
      win->solver_failed = true;
      win->solver_message = summary.message;
      ++timing_.failed_solves;
    }
    // A time offset that moved more than time_offset_max_step_s in this window (its estimate is
    // far from linear at first) is held at that step and the window solved again. (Bounds in
    // Ceres would clamp its step alone: the control points' step, computed for the unclamped
    // offset, no longer fits, the step fails and the damping grows until the offset barely moves.)
    if (attempt > 0 || !win->estimates_offsets) return;
    bool clamped = false;
    for (auto [offset, start] : {std::pair{&imu_time_offset_, win->imu_time_offset_start},
                                 std::pair{&cam_.time_offset, win->camera_time_offset_start}}) {
      if (!problem.HasParameterBlock(offset)) continue;
      const double limited = std::clamp(*offset, start - o_.time_offset_max_step_s, start + o_.time_offset_max_step_s);
      if (limited == *offset) continue;
      *offset = limited;
      held.insert(offset);
      clamped = true;
    }
    if (!clamped) return;
  }
}

void Estimator::BuildProblem(const Window& win, const std::set<const double*>& held, ceres::Problem* problem) {
  for (const auto* list : {&win.fixed, &win.lidar, &win.visual, &win.depth, &win.persistent}) {
    for (const auto& r : *list) {
      problem->AddResidualBlock(const_cast<ceres::CostFunction*>(r.cost), const_cast<ceres::LossFunction*>(r.loss), r.blocks);
    }
  }
  spline::CubicTrajectory& traj = *trajectory_;
  for (int64_t k = win.first_knot; k <= win.last_knot; ++k) {
    double* q = traj.RotationKnot(k).coeffs().data();
    if (problem->HasParameterBlock(q)) problem->SetManifold(q, So3());
  }
  // Visual factors reach knots outside the window: in the problem, held constant (Sec. V-B2).
  for (int64_t k : win.constant_knots) {
    double* q = traj.RotationKnot(k).coeffs().data();
    if (!problem->HasParameterBlock(q)) continue;  // its factors were all dropped
    problem->SetManifold(q, So3());
    problem->SetParameterBlockConstant(q);
    problem->SetParameterBlockConstant(traj.PositionKnot(k).data());
  }
  if (camera_ && problem->HasParameterBlock(cam_.q_ic.coeffs().data())) {
    problem->SetManifold(cam_.q_ic.coeffs().data(), So3());
    problem->SetParameterBlockConstant(cam_.q_ic.coeffs().data());
    problem->SetParameterBlockConstant(cam_.t_ic.data());
  }
  // Also when every factor of the window holds the camera's frames (no q_ic in the problem): a
  // step past zero puts the landmark behind the camera, which fails the evaluation of the step.
  for (double* rho : win.rho_blocks) {
    if (problem->HasParameterBlock(rho)) problem->SetParameterLowerBound(rho, 0, 1e-4);
  }
  if (visual_) visual_->BoundPersistent(problem);
  for (size_t i = 0; i < extrinsics_.size(); ++i) {
    if (!problem->HasParameterBlock(extrinsics_[i].q.coeffs().data())) continue;
    problem->SetManifold(extrinsics_[i].q.coeffs().data(), So3());
    problem->SetParameterBlockConstant(extrinsics_[i].q.coeffs().data());
    problem->SetParameterBlockConstant(extrinsics_[i].t.data());
  }
  for (double* offset : {&imu_time_offset_, &cam_.time_offset}) {
    // t_C: held until the rotation alignment has found it (AlignCameraTimeOffset), then following
    // t_I until that has settled.
    const bool hold = !win.estimates_offsets ||
                      (offset == &cam_.time_offset && (offsets_.CameraFollowsImu() || !offsets_.CameraAligned())) ||
                      held.count(offset) > 0;
    if (problem->HasParameterBlock(offset) && hold) problem->SetParameterBlockConstant(offset);
  }
  if (!EstimatesGravity() && problem->HasParameterBlock(gravity_tilt_.data())) {
    problem->SetParameterBlockConstant(gravity_tilt_.data());
  }
}

std::vector<double*> Estimator::BlocksToMarginalize(const Window& win) {
  spline::CubicTrajectory& traj = *trajectory_;
  std::vector<double*> drop;
  for (int64_t k = win.first_knot; k < win.first_knot + o_.eta; ++k) {
    drop.push_back(traj.RotationKnot(k).coeffs().data());
    drop.push_back(traj.PositionKnot(k).data());
  }
  // Persistent landmarks lost in this window leave the state (and the prior) here.
  if (visual_) visual_->AddLostPersistent(win, &drop);
  if (win.index > 0) {
    drop.push_back(BiasOf(win.index - 1).gyro.data());
    drop.push_back(BiasOf(win.index - 1).accel.data());
  }
  return drop;
}

void Estimator::HoldInConditional(const Window& win, const std::set<double*>& knots, factor::Marginalizer* m) {
  spline::CubicTrajectory& traj = *trajectory_;
  // With the camera, the conditional that moves the marginalized knots later also follows the
  // reprojection factors that touch them (landmarks, held knots and extrinsics fixed); the prior
  // stays LiDAR-inertial: those observations are used again with the knots held. Factors whose
  // landmark or observation left the keyframe window since the solve (outliers, the
  // marginalized keyframe's landmarks) are not read: their inverse distance is gone. The
  // inverse distances of those read are held.
  if (visual_) visual_->HoldInConditional(win, knots, m);
  for (int64_t k : win.constant_knots) {
    m->SetConstant(traj.RotationKnot(k).coeffs().data());
    m->SetConstant(traj.PositionKnot(k).data());
  }
  if (camera_) {
    for (double* b : visual_->BlocksHeldInPriors()) m->SetConstant(b);
  }
}

void Estimator::Marginalize(Window* win) {
  spline::CubicTrajectory& traj = *trajectory_;
  factor::Marginalizer m;
  for (int64_t k = win->first_knot; k <= win->last_knot; ++k) m.SetQuaternion(traj.RotationKnot(k).coeffs().data());
  for (size_t i = 0; i < extrinsics_.size(); ++i) {
    m.SetConstant(extrinsics_[i].q.coeffs().data());
    m.SetConstant(extrinsics_[i].t.data());
  }
  // With estimator.opt_time_offset the offsets are in the prior from the start, also while they
  // are still held in the solves (before time_offset_delay_s): the prior then keeps how the
  // control points move with them. Left out until then, the first windows that estimate them
  // find the boundary knots pinned by a prior that knows nothing of them (measured, noise-free,
  // 20 ms off: 15.1 instead of 16.4 ms after 1.4 s, 0.2-0.4 ms more bias once converged; without
  // the random walk below, either way the estimate crept for a minute).
  if (!o_.opt_time_offset) {
    m.SetConstant(&imu_time_offset_);
    m.SetConstant(&cam_.time_offset);
  }
  if (!EstimatesGravity()) m.SetConstant(gravity_tilt_.data());
  for (const auto* list : {&win->fixed, &win->lidar}) {
    for (const auto& r : *list) m.AddFactor(r.cost, r.loss, r.blocks);
  }
  for (const auto& r : win->persistent) {  // one that does not evaluate would fail the marginalization
    double residual[2];
    if (r.cost->Evaluate(r.blocks.data(), residual, nullptr)) m.AddFactor(r.cost, r.loss, r.blocks);
  }
  const std::vector<double*> drop = BlocksToMarginalize(*win);
  const std::set<double*> knots(drop.begin(), drop.begin() + 2 * o_.eta);  // the marginalized control points
  Smoothing s;
  const bool smoothing = SmoothingWindows() > 0;
  if (smoothing) HoldInConditional(*win, knots, &m);
  std::unique_ptr<factor::PriorFactor> prior = m.Marginalize(drop, {}, smoothing ? &s.conditional : nullptr);
  if (!prior) log_.Warn("window ", win->index, ": marginalization failed; the next window starts without a prior");
  prior_ = std::move(prior);
  if (prior_ && o_.opt_time_offset) {
    // The offsets drift (random walk): what older windows said of them, linearized where the
    // estimate was then, fades instead of holding the estimate there for good.
    const double window_s = NsToSec(grid_.window_ns);
    const double walk = offsets_.Settled() ? o_.imu_time_offset_settled_walk : o_.imu_time_offset_walk;
    prior_->Diffuse(&imu_time_offset_, walk * walk * window_s);
    prior_->Diffuse(&cam_.time_offset, o_.camera_time_offset_walk * o_.camera_time_offset_walk * window_s);
  }
  if (visual_) visual_->ForgetLost();
  if (prior_ && smoothing && !s.conditional.gone.empty()) {
    for (const factor::PriorBlock& b : s.conditional.gone) s.write.push_back(knots.count(b.address) > 0);
    smoothing_.push_back(std::move(s));
    while (static_cast<int>(smoothing_.size()) > SmoothingWindows()) smoothing_.pop_front();
  } else {
    smoothing_.clear();  // a broken chain: nothing older can be moved consistently
  }
  if (win->index > 0) biases_.DropOldest();
}

int Estimator::SmoothingWindows() const {
  return static_cast<int>(std::ceil(o_.smoothing_lag_s / NsToSec(grid_.window_ns) - 1e-9));
}

void Estimator::Smooth() {
  // Newest first: the kept blocks of the newest conditional are in the window just solved (read
  // from memory); those of an older one are the marginalized blocks of the next (just computed).
  std::map<const double*, std::vector<double>> value;
  for (auto it = smoothing_.rbegin(); it != smoothing_.rend(); ++it) {
    const factor::Conditional& c = it->conditional;
    Eigen::VectorXd dx_kept(c.KeptTangentSize());
    int offset = 0;
    for (const factor::PriorBlock& b : c.kept) {
      const double* x = b.x0.data();  // not moved since (no newer conditional holds it)
      if (it == smoothing_.rbegin()) {
        x = b.address;
      } else if (const auto v = value.find(b.address); v != value.end()) {
        x = v->second.data();
      }
      factor::BlockMinus(b, x, dx_kept.data() + offset);
      offset += b.TangentSize();
    }
    const Eigen::VectorXd dx_gone = c.Gone(dx_kept);
    offset = 0;
    for (size_t i = 0; i < c.gone.size(); ++i) {
      const factor::PriorBlock& b = c.gone[i];
      std::vector<double> x(static_cast<size_t>(b.size));
      factor::BlockPlus(b, dx_gone.data() + offset, x.data());
      if (it->write[i]) std::copy(x.begin(), x.end(), b.address);
      value[b.address] = std::move(x);
      offset += b.TangentSize();
    }
  }
}

}  // namespace clic::estimator
