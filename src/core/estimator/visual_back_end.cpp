// VisualBackEnd: the keyframe window, its landmarks and reprojection factors (paper Sec. V-B2).
#include "clic/estimator/visual_back_end.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "clic/factor/loss.h"
#include "clic/factor/visual_factor.h"
#include "clic/visual/triangulation.h"
#include "window.h"

namespace clic::estimator {

namespace {

/// Where a frame stamp falls on the knot grid for ReprojectionFactor (segment by the exposure
/// time, offset from the stamp: the factor adds t_C itself).
std::optional<factor::SplineTime> FrameTime(const spline::CubicTrajectory& traj, int64_t stamp_ns, int64_t image_ns) {
  const auto sp = traj.Locate(image_ns);
  if (!sp) return std::nullopt;
  return factor::SplineTime{sp->segment, static_cast<double>(stamp_ns - traj.KnotTimeNs(sp->segment))};
}

/// A frame whose pose mixes held and active control points would let the reprojection error of a
/// mostly held pose move the active ones through a small B-spline weight (an amplified, unstable
/// pull on the velocity): only frames entirely held or entirely active are used.
bool Unmixed(const factor::SplineTime& t, int64_t first_knot, int64_t last_knot) {
  return factor::LastKnot(t.segment) < first_knot || (t.segment >= first_knot && factor::LastKnot(t.segment) <= last_knot);
}

/// A frame entirely before the window: its pose is held (and so are the extrinsic and t_C, which
/// are not estimated yet). Both frames held: the residual depends on rho alone; the anchor held:
/// on the target's knots and rho.
bool Held(const factor::SplineTime& t, int64_t first_knot) { return factor::LastKnot(t.segment) < first_knot; }

/// Keeps the reprojection residuals that evaluate at the current state, with what each observes
/// (a parallel list); hands each other one's record to `dropped`. Returns how many were dropped.
template <typename Obs, typename Dropped>
size_t KeepEvaluable(std::vector<Window::Residual>* residuals, std::vector<Obs>* observed, Dropped dropped) {
  size_t kept = 0, n = 0;
  for (size_t i = 0; i < residuals->size(); ++i) {
    const Window::Residual& r = (*residuals)[i];
    double residual[2];
    if (r.cost->Evaluate(r.blocks.data(), residual, nullptr)) {
      (*residuals)[kept] = r;
      (*observed)[kept] = (*observed)[i];
      ++kept;
      continue;
    }
    dropped((*observed)[i]);
    ++n;
  }
  residuals->resize(kept);
  observed->resize(kept);
  return n;
}

}  // namespace

VisualBackEnd::VisualBackEnd(const CameraOptions& options, std::shared_ptr<const visual::CameraModel> camera,
                             bool estimate_time_offset, std::optional<spline::CubicTrajectory>& trajectory,
                             CameraCalibration& calibration, const ScanMapper& mapper, Timing& timing, Logger log)
    : o_(options),
      camera_(std::move(camera)),
      estimate_time_offset_(estimate_time_offset),
      trajectory_(trajectory),
      cal_(calibration),
      mapper_(mapper),
      timing_(timing),
      log_(std::move(log)),
      keyframes_(std::make_unique<visual::KeyframeWindow>(options.keyframes)) {
  std::string error;
  ceres::LossFunction* loss = nullptr;
  if (!factor::MakeLoss(o_.visual.loss, &loss, &error)) throw std::invalid_argument("visual.loss: " + error);
  loss_.reset(loss);  // null for "none"
}

VisualBackEnd::~VisualBackEnd() = default;

std::vector<double*> VisualBackEnd::BlocksHeldInPriors() const {
  std::vector<double*> held = {cal_.q_ic.coeffs().data(), cal_.t_ic.data()};
  if (!estimate_time_offset_) held.push_back(&cal_.time_offset);
  return held;
}

void VisualBackEnd::RemoveOutliersAndSlide(Window* win) {
  RemoveOutliers(win);
  // Landmarks anchored in the oldest keyframe: marginalized into the prior (their information is
  // kept there, so they must not live on: re-anchoring them would count their observations twice),
  // or, with visual.marginalize_landmarks false, moved to their next observation.
  const bool marginalize = o_.visual.marginalize_landmarks;
  const auto transfer = [this, marginalize](const visual::Landmark& l) {
    return marginalize ? std::optional<double>() : TransferAnchor(l);
  };
  for (int k = 0; k < win->keyframes_to_marginalize; ++k) {
    if (marginalize) MarginalizeOldestKeyframe(win);
    keyframes_->RemoveOldest(transfer);
  }
}

void VisualBackEnd::BoundPersistent(ceres::Problem* problem) {
  for (auto& [id, pl] : persistent_) {
    if (problem->HasParameterBlock(&pl.rho)) problem->SetParameterLowerBound(&pl.rho, 0, 1e-4);
  }
}

void VisualBackEnd::AddLostPersistent(const Window& win, std::vector<double*>* drop) {
  // Only the priors and their own factors can hold their inverse distance.
  if (std::none_of(persistent_.begin(), persistent_.end(), [](const auto& p) { return p.second.lost; })) return;
  std::set<const double*> held;
  for (const auto* list : {&win.fixed, &win.persistent}) {
    for (const auto& r : *list) held.insert(r.blocks.begin(), r.blocks.end());
  }
  for (auto& [id, pl] : persistent_) {
    if (pl.lost && held.count(&pl.rho)) drop->push_back(&pl.rho);
  }
}

void VisualBackEnd::HoldInConditional(const Window& win, const std::set<double*>& knots,
                                      factor::Marginalizer* m) const {
  for (size_t i = 0; i < win.visual.size(); ++i) {
    const auto& r = win.visual[i];
    const Window::VisualObs& v = win.visual_obs[i];
    if (!keyframes_->Has(v.id, v.frame_ns, v.anchor_ns)) continue;
    if (std::any_of(r.blocks.begin(), r.blocks.end(), [&](double* b) { return knots.count(b) > 0; })) {
      m->AddConditionalFactor(r.cost, r.loss, r.blocks);
      m->SetConstant(&keyframes_->Landmarks().at(v.id).rho);
    }
  }
}

void VisualBackEnd::ForgetLost() {
  for (auto it = persistent_.begin(); it != persistent_.end();) it = it->second.lost ? persistent_.erase(it) : std::next(it);
}

void VisualBackEnd::MoveAnchors(const Eigen::Isometry3d& delta) {
  for (auto& [id, l] : persistent_) l.T_w_ca = delta * l.T_w_ca;
}

double VisualBackEnd::ObsSigma(int64_t anchor_ns, int64_t frame_ns) const {
  const VisualOptions& c = o_.visual;
  const double age = std::abs(NsToSec(frame_ns - anchor_ns));
  return std::sqrt(c.sigma_px * c.sigma_px + c.track_drift_px * c.track_drift_px * age);
}

std::optional<Eigen::Isometry3d> VisualBackEnd::CameraPose(int64_t stamp_ns) const {
  if (!trajectory_) return std::nullopt;
  const auto pose = trajectory_->PoseAt(cal_.ImageTime(stamp_ns));
  if (!pose) return std::nullopt;
  return Eigen::Isometry3d(Eigen::Translation3d(pose->p_w_b + pose->q_w_b * cal_.t_ic) * (pose->q_w_b * cal_.q_ic));
}

std::optional<double> VisualBackEnd::TransferAnchor(const visual::Landmark& l) const {
  const auto T_a = CameraPose(l.obs[0].frame_ns);
  const auto T_b = CameraPose(l.obs[1].frame_ns);
  if (!T_a || !T_b || !(l.rho > 0.0)) return std::nullopt;
  const Eigen::Vector3d p_b = T_b->inverse() * (*T_a * (l.obs[0].bearing / l.rho));
  const double d = l.obs[1].bearing.dot(p_b);
  if (!(d >= o_.visual.min_depth && d <= o_.visual.max_depth)) return std::nullopt;
  return 1.0 / d;
}

void VisualBackEnd::AddToWindow(std::deque<ImageFrontEnd::Frame>* waiting, Window* win) {
  const auto transfer = [this](const visual::Landmark& l) { return TransferAnchor(l); };
  std::optional<std::set<uint64_t>> seen_last;  // persistent landmarks in the window's last frame
  std::deque<ImageFrontEnd::Frame>& frames = *waiting;
  while (!frames.empty() && cal_.ImageTime(frames.front().t_ns) < win->end_ns) {
    ImageFrontEnd::Frame f = std::move(frames.front());
    frames.pop_front();
    const auto T_w_c = CameraPose(f.t_ns);
    if (!T_w_c) continue;  // before the initialization
    if (!persistent_.empty()) {  // their features are no new landmarks of the keyframe window
      seen_last.emplace();
      ImageFrontEnd::Frame rest;
      rest.t_ns = f.t_ns;
      for (size_t i = 0; i < f.ids.size(); ++i) {
        const auto it = persistent_.find(f.ids[i]);
        if (it != persistent_.end()) {
          if (!it->second.lost) win->persistent_obs.push_back({f.ids[i], f.t_ns, f.uv[i]});
          seen_last->insert(f.ids[i]);
          continue;
        }
        rest.ids.push_back(f.ids[i]);
        rest.uv.push_back(f.uv[i]);
        rest.bearings.push_back(f.bearings[i]);
      }
      f = std::move(rest);
    }
    const auto slide = keyframes_->Add(f.t_ns, Eigen::Quaterniond(T_w_c->linear()), f.ids, f.uv, f.bearings);
    if (slide == visual::KeyframeWindow::Slide::kMarginalizeOldest) {
      ++win->keyframes_to_marginalize;  // after the solve, at the optimized state
    } else if (slide == visual::KeyframeWindow::Slide::kDropSecondNewest) {
      keyframes_->DropSecondNewest(transfer);
    }
  }
  if (seen_last) {  // a persistent landmark the last frame does not track is lost for good
    for (auto& [id, pl] : persistent_) pl.lost = pl.lost || seen_last->count(id) == 0;
  }
  Triangulate();
  AddFactors(win);
  AddPersistentFactors(win);
}

void VisualBackEnd::Triangulate() {
  const VisualOptions& c = o_.visual;
  const double min_angle = c.min_triangulation_angle_deg * M_PI / 180.0;
  for (auto& [id, l] : keyframes_->Landmarks()) {
    if (l.triangulated || static_cast<int>(l.obs.size()) < c.min_observations) continue;
    std::vector<Eigen::Isometry3d> poses;
    std::vector<Eigen::Vector3d> bearings;
    for (const visual::Observation& ob : l.obs) {
      const auto T = CameraPose(ob.frame_ns);
      if (!T) break;
      poses.push_back(*T);
      bearings.push_back(ob.bearing);
    }
    if (poses.size() != l.obs.size() || visual::MaxRayAngle(poses, bearings) < min_angle) continue;
    const auto p_w = visual::TriangulateRays(poses, bearings);
    bool ok = p_w.has_value();
    for (size_t k = 0; ok && k < poses.size(); ++k) {
      const Eigen::Vector3d p_c = poses[k].inverse() * *p_w;
      Eigen::Vector2d uv;
      ok = bearings[k].dot(p_c) > 0.0 && camera_->Project(p_c, &uv) && (uv - l.obs[k].uv).norm() <= c.max_reprojection_px;
    }
    const double depth = ok ? bearings[0].dot(poses[0].inverse() * *p_w) : 0.0;
    if (!ok || depth < c.min_depth || depth > c.max_depth) continue;  // tried again with more observations
    l.rho = 1.0 / depth;
    l.triangulated = true;
    ++timing_.landmarks_triangulated;
    if (c.lidar_depth_sigma > 0.0 && !mapper_.Map().Empty()) {
      LidarDepth(poses[0], bearings[0], *p_w, &l);
      timing_.landmarks_lidar_depth += l.rho_lidar > 0.0;
    }
  }
}

void VisualBackEnd::LidarDepth(const Eigen::Isometry3d& T_w_c, const Eigen::Vector3d& bearing, const Eigen::Vector3d& p_w,
                           visual::Landmark* l) const {
  constexpr double kMinCosIncidence = 0.2;  // rays more grazing than ~78 deg to the plane's normal: no depth
  constexpr double kMaxDisagreement = 0.5;  // the map's depth within this fraction of the triangulated one
  const VisualOptions& c = o_.visual;
  const Eigen::Vector3d ray = T_w_c.linear() * bearing, center = T_w_c.translation();
  Eigen::Vector3d x = p_w;
  double s = 0.0, cos_incidence = 0.0;
  for (int round = 0; round < 2; ++round) {  // the plane near the triangulated point, then near the ray's hit
    const auto plane = mapper_.Map().FindPlane(x);
    if (!plane) return;
    cos_incidence = plane->normal.dot(ray);
    if (std::abs(cos_incidence) < kMinCosIncidence) return;
    s = -(plane->normal.dot(center) + plane->d) / cos_incidence;
    if (!(s >= c.min_depth && s <= c.max_depth)) return;
    x = center + s * ray;
  }
  const double triangulated = 1.0 / l->rho;
  if (std::abs(s - triangulated) > kMaxDisagreement * triangulated) return;  // another surface
  l->rho = l->rho_lidar = 1.0 / s;
  l->rho_lidar_sigma = c.lidar_depth_sigma / std::abs(cos_incidence) / (s * s);
}

VisualBackEnd::Residual VisualBackEnd::MakeResidual(visual::Landmark& l, size_t k,
                                                        const std::vector<factor::SplineTime>& times,
                                                        int64_t first_knot) {
  Residual out;
  if (Held(times[0], first_knot) && Held(times[k], first_knot)) {
    const auto T_a = CameraPose(l.obs[0].frame_ns), T_b = CameraPose(l.obs[k].frame_ns);
    if (T_a && T_b) {
      out.cost = std::make_unique<factor::HeldFramesReprojectionFactor>(T_b->inverse() * *T_a, l.obs[0].bearing,
                                                                        l.obs[k].uv, camera_, ObsSigma(l.obs[0].frame_ns, l.obs[k].frame_ns));
      out.blocks = factor::HeldFramesReprojectionFactor::Blocks(&l.rho);
      return out;
    }
  }
  spline::CubicTrajectory& traj = *trajectory_;
  if (Held(times[0], first_knot)) {
    if (const auto T_a = CameraPose(l.obs[0].frame_ns)) {
      const Eigen::Isometry3d T_i_c = Eigen::Translation3d(cal_.t_ic) * cal_.q_ic;
      auto cost = std::make_unique<factor::HeldAnchorReprojectionFactor>(
          *T_a, times[k], static_cast<double>(trajectory_->DtNs()), T_i_c, l.obs[0].bearing, l.obs[k].uv,
          camera_, ObsSigma(l.obs[0].frame_ns, l.obs[k].frame_ns));
      out.blocks = cost->Blocks(traj, &l.rho, &cal_.time_offset);
      for (int m = 0; m < factor::kOrder; ++m) out.knots.push_back(times[k].segment + m);
      out.cost = std::move(cost);
      return out;
    }
  }
  auto cost = std::make_unique<factor::ReprojectionFactor>(times[0], times[k], static_cast<double>(trajectory_->DtNs()),
                                                           l.obs[0].bearing, l.obs[k].uv, camera_, ObsSigma(l.obs[0].frame_ns, l.obs[k].frame_ns));
  out.blocks = cost->Blocks(traj, cal_.q_ic.coeffs().data(), cal_.t_ic.data(), &l.rho, &cal_.time_offset);
  out.knots = cost->Knots();
  out.cost = std::move(cost);
  return out;
}

bool VisualBackEnd::ObservationTimes(const visual::Landmark& l, int64_t first_knot,
                                 std::vector<factor::SplineTime>* times) const {
  times->clear();
  bool active = false;
  for (const visual::Observation& ob : l.obs) {
    const auto t = FrameTime(*trajectory_, ob.frame_ns, cal_.ImageTime(ob.frame_ns));
    if (!t) return false;
    times->push_back(*t);
    active = active || factor::LastKnot(t->segment) >= first_knot;
  }
  return active;
}

void VisualBackEnd::AddFactors(Window* win) {
  std::set<int64_t> constant_knots;
  for (auto& [id, l] : keyframes_->Landmarks()) {
    if (!l.triangulated || l.obs.size() < 2) continue;
    std::vector<factor::SplineTime> times;
    if (!ObservationTimes(l, win->first_knot, &times)) continue;
    // A frame whose pose mixes held and active control points would let the reprojection error of
    // a mostly held pose move the active ones with a small B-spline weight (an amplified, unstable
    // pull): only frames entirely held or entirely active are used.
    if (!Unmixed(times[0], win->first_knot, win->last_knot)) continue;
    const size_t before = win->visual.size();
    for (size_t k = 1; k < l.obs.size(); ++k) {
      if (!Unmixed(times[k], win->first_knot, win->last_knot)) continue;
      Residual r = MakeResidual(l, k, times, win->first_knot);
      for (int64_t knot : r.knots) {
        if (knot < win->first_knot || knot > win->last_knot) constant_knots.insert(knot);
      }
      win->visual.push_back({r.cost.get(), loss_.get(), std::move(r.blocks)});
      win->visual_obs.push_back({id, l.obs[k].frame_ns, l.obs[0].frame_ns});
      win->visual_owned.push_back(std::move(r.cost));
    }
    if (win->visual.size() > before) {
      win->rho_blocks.push_back(&l.rho);
      if (l.rho_lidar > 0.0) {
        win->visual_owned.push_back(std::make_unique<factor::InverseDistancePriorFactor>(l.rho_lidar, l.rho_lidar_sigma));
        win->depth.push_back({win->visual_owned.back().get(), nullptr, factor::InverseDistancePriorFactor::Blocks(&l.rho)});
      }
    }
  }
  win->constant_knots.assign(constant_knots.begin(), constant_knots.end());
  timing_.visual_factors += static_cast<int64_t>(win->visual.size());
}

bool VisualBackEnd::MakePersistent(uint64_t id, const visual::Landmark& l, int64_t newest_ns) {
  const VisualOptions& c = o_.visual;
  if (!(c.persistent_min_depth > 0.0) || static_cast<int>(persistent_.size()) >= c.max_persistent) return false;
  if (!(l.rho > 0.0) || 1.0 / l.rho < c.persistent_min_depth || l.obs.back().frame_ns != newest_ns) return false;
  const auto T_a = CameraPose(l.obs[0].frame_ns);
  if (!T_a || persistent_.count(id)) return false;
  persistent_[id] = PersistentLandmark{*T_a, l.obs[0].bearing, l.rho, l.obs[0].frame_ns, false};
  ++timing_.landmarks_persistent;
  return true;
}

void VisualBackEnd::AddPersistentFactors(Window* win) {
  const Eigen::Isometry3d T_i_c = Eigen::Translation3d(cal_.t_ic) * cal_.q_ic;
  spline::CubicTrajectory& traj = *trajectory_;
  for (const Window::PersistentObs& ob : win->persistent_obs) {
    PersistentLandmark& pl = persistent_.at(ob.id);
    const auto t = FrameTime(traj, ob.frame_ns, cal_.ImageTime(ob.frame_ns));
    if (!t || !(t->segment >= win->first_knot && factor::LastKnot(t->segment) <= win->last_knot)) continue;
    auto cost = std::make_unique<factor::HeldAnchorReprojectionFactor>(
        pl.T_w_ca, *t, static_cast<double>(trajectory_->DtNs()), T_i_c, pl.bearing, ob.uv, camera_,
        ObsSigma(pl.anchor_ns, ob.frame_ns));
    win->persistent.push_back({cost.get(), loss_.get(), cost->Blocks(traj, &pl.rho, &cal_.time_offset)});
    win->visual_owned.push_back(std::move(cost));
    win->persistent_factor_obs.push_back(ob);
  }
  timing_.persistent_observations += static_cast<int64_t>(win->persistent.size());
}

void VisualBackEnd::CheckPersistent(Window* win) {
  const VisualOptions& c = o_.visual;
  for (size_t i = 0; i < win->persistent.size(); ++i) {
    const auto& r = win->persistent[i];
    double residual[2];
    const bool ok = r.cost->Evaluate(r.blocks.data(), residual, nullptr);
    const Window::PersistentObs& ob = win->persistent_factor_obs[i];
    PersistentLandmark& pl = persistent_.at(ob.id);
    if (!ok || Eigen::Vector2d(residual[0], residual[1]).norm() * ObsSigma(pl.anchor_ns, ob.frame_ns) > c.outlier_px) {
      pl.lost = true;
      ++timing_.visual_outliers;
    }
  }
  for (auto& [id, pl] : persistent_) pl.lost = pl.lost || !(pl.rho >= 1.0 / c.max_depth && pl.rho <= 1.0 / c.min_depth);
}

void VisualBackEnd::MarginalizeOldestKeyframe(Window* win) {
  spline::CubicTrajectory& traj = *trajectory_;
  factor::Marginalizer m;
  std::vector<std::unique_ptr<ceres::CostFunction>> costs;  // must outlive Marginalize()
  std::vector<double*> drop;
  bool kept = false;  // a persistent landmark's factors (its inverse distance stays in the prior)
  const int64_t newest_ns = keyframes_->Frames().back().t_ns;
  for (uint64_t id : keyframes_->AnchoredInOldest()) {
    visual::Landmark& l = keyframes_->Landmarks().at(id);
    std::vector<factor::SplineTime> times;
    // Only what the window used: an untriangulated landmark (rho 0, a point at infinity) has no
    // factors, and marginalizing it would turn its bearings into a rotation prior tied to frozen poses.
    if (!l.triangulated || l.obs.size() < 2 || !ObservationTimes(l, win->first_knot, &times)) continue;
    if (!Unmixed(times[0], win->first_knot, win->last_knot)) continue;
    // Persistent: the same factors on the landmark's new inverse distance, which is kept.
    double* rho = MakePersistent(id, l, newest_ns) ? &persistent_.at(id).rho : &l.rho;
    for (size_t k = 1; k < l.obs.size(); ++k) {
      if (!Unmixed(times[k], win->first_knot, win->last_knot)) continue;
      Residual r = MakeResidual(l, k, times, win->first_knot);
      std::replace(r.blocks.begin(), r.blocks.end(), &l.rho, rho);
      double residual[2];  // one that does not evaluate would fail the whole marginalization
      if (!r.cost->Evaluate(r.blocks.data(), residual, nullptr)) continue;
      for (int64_t knot : r.knots) {
        double* q = traj.RotationKnot(knot).coeffs().data();
        double* p = traj.PositionKnot(knot).data();
        if (knot < win->first_knot) {
          m.SetConstant(q);
          m.SetConstant(p);
        } else {
          m.SetQuaternion(q);
        }
      }
      m.AddFactor(r.cost.get(), loss_.get(), r.blocks);
      costs.push_back(std::move(r.cost));
    }
    if (l.rho_lidar > 0.0) {
      costs.push_back(std::make_unique<factor::InverseDistancePriorFactor>(l.rho_lidar, l.rho_lidar_sigma));
      m.AddFactor(costs.back().get(), nullptr, factor::InverseDistancePriorFactor::Blocks(rho));
    }
    if (rho == &l.rho) drop.push_back(rho);
    kept = kept || rho != &l.rho;
  }
  if (drop.empty() && !kept) return;
  for (double* b : BlocksHeldInPriors()) m.SetConstant(b);
  std::unique_ptr<factor::PriorFactor> prior = m.Marginalize(drop);
  if (!prior) return;
  win->fixed.push_back({prior.get(), nullptr, prior->Addresses()});
  win->owned.push_back(std::move(prior));
}


void VisualBackEnd::DropUnprojectable(Window* win) {
  size_t dropped = KeepEvaluable(&win->visual, &win->visual_obs, [&](const Window::VisualObs& v) {
    keyframes_->RemoveObservation(v.id, v.frame_ns);
  });
  dropped += KeepEvaluable(&win->persistent, &win->persistent_factor_obs,
                           [&](const Window::PersistentObs& ob) { persistent_.at(ob.id).lost = true; });
  if (dropped == 0) return;
  timing_.visual_outliers += static_cast<int64_t>(dropped);
  timing_.visual_unprojectable += static_cast<int64_t>(dropped);
  log_.LogOnce(LogLevel::kInfo, "visual-unprojectable",
               "an observation whose landmark cannot be projected into its frame (behind the camera or beyond its "
               "lens: a track that slid onto another surface) is dropped as an outlier before the solve; counted in "
               "timing.json visual_unprojectable (reported once)");
}

void VisualBackEnd::RemoveOutliers(Window* win) {
  CheckPersistent(win);
  const VisualOptions& c = o_.visual;
  std::vector<std::pair<uint64_t, int64_t>> outliers;
  for (size_t i = 0; i < win->visual.size(); ++i) {
    const auto& r = win->visual[i];
    double residual[2];
    const bool ok = r.cost->Evaluate(r.blocks.data(), residual, nullptr);
    const Window::VisualObs& v = win->visual_obs[i];
    if (!ok || Eigen::Vector2d(residual[0], residual[1]).norm() * ObsSigma(v.anchor_ns, v.frame_ns) > c.outlier_px) {
      outliers.emplace_back(v.id, v.frame_ns);
    }
  }
  std::vector<uint64_t> bad;
  for (const auto& [id, l] : keyframes_->Landmarks()) {
    if (l.triangulated && !(l.rho >= 1.0 / c.max_depth && l.rho <= 1.0 / c.min_depth)) bad.push_back(id);
  }
  for (const auto& [id, frame_ns] : outliers) keyframes_->RemoveObservation(id, frame_ns);
  for (uint64_t id : bad) keyframes_->RemoveLandmark(id);
  timing_.visual_outliers += static_cast<int64_t>(outliers.size() + bad.size());
}

std::vector<Eigen::Vector3d> VisualBackEnd::Landmarks() const {
  std::vector<Eigen::Vector3d> out;
  if (!keyframes_) return out;
  for (const auto& [id, l] : keyframes_->Landmarks()) {
    if (!l.triangulated || !(l.rho > 0.0)) continue;
    const auto T = CameraPose(l.obs[0].frame_ns);
    if (T) out.push_back(*T * (l.obs[0].bearing / l.rho));
  }
  for (const auto& [id, pl] : persistent_) out.push_back(pl.T_w_ca * (pl.bearing / pl.rho));
  return out;
}

}  // namespace clic::estimator
