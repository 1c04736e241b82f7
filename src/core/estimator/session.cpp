#include "clic/estimator/session.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include "clic/common/imu_integration.h"

namespace clic::estimator {
namespace {

/// How well offsets that have settled are known (s): the second run's prior on them (measured:
/// the first runs settle within 0.1-0.6 ms of the truth).
constexpr double kSettledOffsetSigma = 5e-4;

std::string PathIn(const std::string& dir, const char* name) { return (std::filesystem::path(dir) / name).string(); }

std::string MakeOutDir(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create the output folder " + dir + ": " + ec.message());
  return dir;
}

}  // namespace

Session::Session(const EstimatorOptions& options, const SessionOptions& session, const std::string& effective_config,
                 Logger logger)
    : o_(session),
      log_(std::move(logger)),
      config_yaml_(effective_config),
      options_(options),
      run_{std::make_unique<Estimator>(options, log_),
           std::make_unique<TrajectoryWriter>(PathIn(MakeOutDir(session.out_dir), "trajectory.tum")),
           lidar::GlobalMap(session.map_voxel, static_cast<size_t>(session.max_map_points), options.loop.enable)},
      keeping_(options.opt_time_offset && options.time_offset_rerun) {
  if (!run_.writer->Ok()) throw std::runtime_error("cannot write " + PathIn(o_.out_dir, "trajectory.tum"));
  run_.map = NewMap();
  std::ofstream(PathIn(o_.out_dir, "config_used.yaml")) << config_yaml_;
  if (keeping_) run_.estimator->RecordTrackedFrames(true);
}

Session::~Session() = default;

void Session::AddImu(const ImuSample& s) {
  if (!CheckTime("imu", s.t_ns)) return;
  if (imu_history_.empty() || s.t_ns > imu_history_.back().t_ns) imu_history_.push_back(s);
  while (imu_history_.front().t_ns < s.t_ns - SecToNs(options_.health.seed_max_age_s + 1.0)) imu_history_.pop_front();
  if (first_ns_ < 0) first_ns_ = s.t_ns;
  last_ns_ = std::max(last_ns_, s.t_ns);
  Feed(run_.estimator.get(), s);
  predictor_.AddImu(s, run_.estimator->ImuTimeOffset(), run_.estimator->Gravity());
  Keep(s);
}

void Session::AddScan(const LidarScan& scan) {
  if (!CheckTime("lidar" + std::to_string(scan.lidar), scan.end_ns)) return;
  if (first_ns_ < 0) first_ns_ = scan.start_ns;
  last_ns_ = std::max(last_ns_, scan.end_ns);
  // Once for both runs: the features do not depend on the estimate (and are all that is kept).
  const Message planar = lidar::ExtractPlanarScan(scan, options_.features);
  Feed(run_.estimator.get(), planar);
  Keep(planar);
}

void Session::AddImage(const Image& image) {
  if (!CheckTime("camera", image.t_ns)) return;
  if (first_ns_ < 0) first_ns_ = image.t_ns;
  last_ns_ = std::max(last_ns_, image.t_ns);
  Feed(run_.estimator.get(), image);
  if (!run_.estimator->HasCamera() || (!keeping_ && !rerun_)) return;
  auto slot = std::make_shared<CameraSlot>();
  slot->t_ns = image.t_ns;
  slot->image = image;
  pending_slots_.push_back(slot);
  Keep(slot);
  CollectFrames();  // tracked in line (camera.frontend_thread false): at once
}

void Session::Feed(Estimator* estimator, const Message& m) {
  if (const auto* s = std::get_if<ImuSample>(&m)) {
    estimator->AddImu(*s);
  } else if (const auto* scan = std::get_if<lidar::PlanarScan>(&m)) {
    estimator->AddPlanarScan(*scan);
  } else if (const auto* image = std::get_if<Image>(&m)) {
    estimator->AddImage(*image);
  } else {
    const CameraSlot& slot = *std::get<std::shared_ptr<CameraSlot>>(m);
    if (slot.frame) estimator->AddTrackedFrame(*slot.frame);
    else if (slot.image) estimator->AddImage(*slot.image);  // not reached: CatchUp waits for the frame
  }
}

void Session::CollectFrames() {
  for (visual::TrackedFrame& f : run_.estimator->TakeTrackedFrames()) {
    // Frames come in the images' order; an image without one was dropped by the tracker.
    while (!pending_slots_.empty() && pending_slots_.front()->t_ns < f.t_ns) {
      pending_slots_.front()->dropped = true;
      pending_slots_.front()->image.reset();
      pending_slots_.pop_front();
    }
    if (pending_slots_.empty() || pending_slots_.front()->t_ns != f.t_ns) continue;
    pending_slots_.front()->frame = std::move(f);
    pending_slots_.front()->image.reset();
    pending_slots_.pop_front();
  }
}

void Session::Keep(const Message& m) {
  if (rerun_) {
    rerun_->queue.push_back(m);  // the second run takes every message the first does
    return;
  }
  if (!keeping_) return;
  if (DataSeconds() > options_.time_offset_rerun_max_s) {
    log_.Info("time offsets: not settled within estimator.time_offset_rerun_max_s = ", options_.time_offset_rerun_max_s,
              " s of data; the run goes on without starting again (t_I ", run_.estimator->ImuTimeOffset() * 1e3,
              " ms, t_C ", run_.estimator->CameraTimeOffset() * 1e3, " ms)");
    keeping_ = false;
    StopKeeping();
    return;
  }
  kept_.push_back(m);
}

void Session::StopKeeping() {
  std::vector<Message>().swap(kept_);
  pending_slots_.clear();
  run_.estimator->RecordTrackedFrames(false);
}

bool Session::CheckTime(const std::string& sensor, int64_t t_ns) {
  int64_t from_ns = 0;
  switch (clocks_.Observe(sensor, t_ns, SecToNs(options_.health.time_jump_back_s), &from_ns)) {
    case SensorClocks::Stamp::kStale:
      log_.LogOnce(LogLevel::kWarn, "stale-" + sensor, sensor + ": messages stamped before the time went back are "
                   "dropped until its time goes back too (reported once)");
      return false;
    case SensorClocks::Stamp::kWentBack:
      StartOver("time-jump", sensor + " went back in time from " + std::to_string(NsToSec(from_ns)) + " to " +
                                 std::to_string(NsToSec(t_ns)) + " s (beyond health.time_jump_back_s; a looping bag?)",
                t_ns, true);
      return true;
    case SensorClocks::Stamp::kOk:
      return true;
  }
  return true;
}

std::string Session::SegmentPath(const std::string& name) const {
  if (segment_ == 1) return PathIn(o_.out_dir, name.c_str());
  const std::filesystem::path p(name);
  return PathIn(o_.out_dir, (p.stem().string() + "_" + std::to_string(segment_) + p.extension().string()).c_str());
}

void Session::StartOver(const std::string& cause, const std::string& what, int64_t t_ns, bool time_jump) {
  Estimator& est = *run_.estimator;
  est.FinishLoops();
  // The poses final before the divergence (or every pose, when time went back) are kept.
  run_.writer->Write(est.TakeFinalPoses());
  if (time_jump) run_.writer->Write(est.TakeRemainingPoses());
  est.FlushKeyscans();
  AddKeyscans(&run_);
  CorrectMap(&run_);  // (the next estimator's corrections are its own keyscans')
  Timing::Reset reset{t_ns, cause, what, false};
  EstimatorOptions options = options_;
  options.imu.time_offset = est.ImuTimeOffset();  // calibrations found so far carry over
  if (options.camera) options.camera->time_offset = est.CameraTimeOffset();
  auto next = std::make_unique<Estimator>(options, log_);
  std::string how = "a static initialization";
  const auto& healthy = est.LastHealthyState();
  if (!time_jump && healthy && !imu_history_.empty() && options_.health.seed_max_age_s > 0.0 &&
      imu_history_.back().t_ns - healthy->t_ns <= SecToNs(options_.health.seed_max_age_s)) {
    // From the last healthy state, propagated with the IMU to the newest sample.
    Estimator::State x = *healthy;
    const int64_t offset = SecToNs(est.ImuTimeOffset());
    Propagate(imu_history_, imu_history_.back().t_ns + offset, offset, est.Gravity(), &x);
    InitialState seed;
    seed.t_ns = x.t_ns;
    seed.q_w_i = x.q_w_i;
    seed.p_w_i = x.p_w_i;
    seed.v_w = x.v_w;
    seed.gyro_bias = x.gyro_bias;
    seed.accel_bias = x.accel_bias;
    seed.gravity_tilt = x.gravity_tilt;
    next->Seed(seed);
    reset.seeded = true;
    how = "the healthy state at " + std::to_string(NsToSec(healthy->t_ns)) + " s, propagated with the IMU to " +
          std::to_string(NsToSec(x.t_ns)) + " s";
  }
  // A static initialization starts a new world frame (at the origin, its own yaw): its poses and
  // map go to new files, not after the old frame's in the same ones.
  const bool new_segment = time_jump || !reset.seeded;
  const std::string next_files = "trajectory_" + std::to_string(segment_ + 1) + ".tum";
  const std::string line = "reset at " + std::to_string(NsToSec(t_ns)) + " s (" + cause + "): " + what +
                           (time_jump ? "; the run starts over in " + next_files
                                      : "; re-initialized from " + how +
                                            (new_segment ? ", in a new world frame: " + next_files : std::string()));
  run_.writer->Comment(line);
  log_.LogOnce(LogLevel::kWarn, "reset-" + cause, line + " (reported once per cause; timing.json lists every reset)");
  ended_.push_back(RunTimings());
  resets_.push_back(reset);
  // A second run for the time offsets is given up: the messages it would need are of the old run.
  keeping_ = false;
  StopKeeping();
  rerun_.reset();
  first_run_.reset();
  predictor_.Reset();
  run_.estimator = std::move(next);
  run_.map_loops = 0;
  if (new_segment) {
    if (!SaveMap(SegmentPath("map.pcd"))) log_.Error("cannot write ", SegmentPath("map.pcd"));
    if (time_jump) {
      data_s_before_ += NsToSec(last_ns_ - first_ns_);
      first_ns_ = last_ns_ = -1;
      imu_history_.clear();
    }
    ++segment_;
    run_.writer = std::make_unique<TrajectoryWriter>(SegmentPath("trajectory.tum"));
    if (!run_.writer->Ok()) throw std::runtime_error("cannot write " + SegmentPath("trajectory.tum"));
    run_.map = NewMap();
  }
}

Session::Update Session::Process() {
  Update u;
  const Estimator* before = run_.estimator.get();
  const size_t loops_before = before->Timings().loops.size();
  std::vector<spline::TimedPose> final_poses;
  u.windows = Solve(&run_, &final_poses);
  if (!pending_slots_.empty() || keeping_) CollectFrames();
  if (const auto& d = run_.estimator->Diverged()) {
    const auto divergence = *d;
    StartOver(divergence.cause, divergence.what, divergence.t_ns, false);
  } else {
    if (u.windows > 0) {
      Repredict();
      if (keeping_) MaybeStartRerun();
    }
    if (!reported_.offsets_settled && u.windows > 0 && run_.estimator->TimeOffsetsSettled()) {
      u.offsets_settled = reported_.offsets_settled = true;  // once per session
    }
    if (rerun_ && CatchUp(o_.rerun_slice_s > 0.0 ? o_.rerun_slice_s : -1.0, &final_poses)) {
      u.windows = std::max(u.windows, 1);
      u.restarted = true;
    }
  }
  u.final_poses = std::move(final_poses);
  // Since the last Process(): a sensor's time going back starts over when the message comes.
  u.reset = resets_.size() != reported_.resets;
  u.new_segment = segment_ != reported_.segment;
  reported_.resets = resets_.size();
  reported_.segment = segment_;
  const size_t loops = run_.estimator->Timings().loops.size();
  u.loop_applied = run_.estimator.get() == before ? loops > loops_before : loops > 0;
  if (u.windows > 0) {
    u.newest = run_.estimator->LatestState();
    u.degenerate_axis = run_.estimator->DegenerateAxis();
    const spline::CubicTrajectory* traj = run_.estimator->Trajectory();
    if (u.newest && traj) {
      if (const auto w = traj->AngularVelocity(u.newest->t_ns)) u.angular_velocity = *w;
    }
  }
  return u;
}

int Session::Solve(Run* run, std::vector<spline::TimedPose>* final_poses) {
  const int solved = run->estimator->Process();
  if (solved == 0) return 0;
  *final_poses = run->estimator->TakeFinalPoses();
  run->writer->Write(*final_poses);
  AddKeyscans(run);
  return solved;
}

lidar::GlobalMap Session::NewMap() const {
  lidar::GlobalMap map(o_.map_voxel, static_cast<size_t>(o_.max_map_points), options_.loop.enable);
  // A long run's map waits on disk beyond 60 m: the memory stays
  // what a minute's run needs.
  if (!o_.out_dir.empty()) map.SpillTo(PathIn(o_.out_dir, (".map_spill_" + std::to_string(maps_made_++) + ".bin").c_str()), 60.0);
  return map;
}

void Session::AddKeyscans(Run* run) {
  for (const Estimator::NewKeyscan& k : run->estimator->TakeNewKeyscans()) {
    if (!run->map.AddKeyscan(k.t_ns, k.T_w_i, k.points_w) && run->map.Full()) {
      log_.LogOnce(LogLevel::kWarn, "global-map-full", "the global map reached its cap of " +
                   std::to_string(o_.max_map_points) + " points; later keyscans are not saved in map.pcd");
    }
  }
}

void Session::CorrectMap(Run* run) {
  const size_t loops = run->estimator->Timings().loops.size();
  if (loops == run->map_loops) return;
  run->map_loops = loops;
  const size_t moved = run->map.Correct(run->estimator->KeyscanPoses());
  log_.Debug("global map rebuilt at the loop-corrected poses of ", moved, " keyscans (", loops, " loops)");
}

void Session::MaybeStartRerun() {
  const Estimator& first = *run_.estimator;
  if (!first.TimeOffsetsSettled()) return;
  keeping_ = false;
  EstimatorOptions options = options_;
  options.imu.time_offset = first.ImuTimeOffset();
  if (options.camera) options.camera->time_offset = first.CameraTimeOffset();
  // The second run starts from offsets that have settled: with a prior on them and the settled walk.
  options.imu_time_offset_walk = options.imu_time_offset_settled_walk;
  options.time_offset_prior_sigma_s = kSettledOffsetSigma;
  const double d_imu = options.imu.time_offset - options_.imu.time_offset;
  const double d_cam = options.camera ? options.camera->time_offset - options_.camera->time_offset : 0.0;
  settled_data_s_ = DataSeconds();
  if (std::max(std::abs(d_imu), std::abs(d_cam)) <= options_.time_offset_rerun_min_change_s) {
    log_.Info("time offsets settled after ", settled_data_s_, " s of data within ",
              options_.time_offset_rerun_min_change_s * 1e3, " ms of the configured ones (t_I ", d_imu * 1e3,
              " ms, t_C ", d_cam * 1e3, " ms from them): no second run");
    StopKeeping();
    return;
  }
  std::ostringstream change;
  change << std::fixed << std::setprecision(3) << "t_I " << options_.imu.time_offset * 1e3 << " -> "
         << options.imu.time_offset * 1e3 << " ms";
  if (options.camera) {
    change << ", t_C " << options_.camera->time_offset * 1e3 << " -> " << options.camera->time_offset * 1e3 << " ms";
  }
  log_.Info("time offsets settled after ", settled_data_s_, " s of data (", change.str(),
            "): a second run starts from the first message with them and replaces this one once it has caught up "
            "(estimator.time_offset_rerun)");
  const std::string part = PathIn(o_.out_dir, "trajectory.tum.rerun");
  rerun_.emplace(Rerun{Run{std::make_unique<Estimator>(options, log_), std::make_unique<TrajectoryWriter>(part),
                           NewMap()},
                       std::deque<Message>(std::make_move_iterator(kept_.begin()), std::make_move_iterator(kept_.end())),
                       {}, std::chrono::steady_clock::now(), 0.0});
  std::vector<Message>().swap(kept_);  // the slots still pending are in the queue now
  if (!rerun_->run.writer->Ok()) throw std::runtime_error("cannot write " + part);
  // Over the data they settled on, the offsets are held (NCD hand-held, t_I -15 ms: estimated
  // again, t_I is pulled 2.5 ms off by the first motion and the APE doubles); estimated after it.
  if (const auto x = first.LatestState()) rerun_->run.estimator->HoldTimeOffsetsUntil(x->t_ns);
}

bool Session::CatchUp(double budget_s, std::vector<spline::TimedPose>* poses) {
  using Clock = std::chrono::steady_clock;
  const Clock::time_point t_start = Clock::now();
  Rerun& r = *rerun_;
  while (!r.queue.empty()) {
    if (const auto* slot = std::get_if<std::shared_ptr<CameraSlot>>(&r.queue.front())) {
      if ((*slot)->dropped) {  // as the first run did
        r.queue.pop_front();
        continue;
      }
      if (!(*slot)->frame) {  // the first run's tracker is a few images behind: wait for them
        run_.estimator->FinishTracking();
        CollectFrames();
        if (!(*slot)->frame && !(*slot)->dropped) (*slot)->dropped = true;  // never taken by the tracker
        continue;
      }
    }
    Feed(r.run.estimator.get(), r.queue.front());
    r.queue.pop_front();
    std::vector<spline::TimedPose> final_poses;
    if (Solve(&r.run, &final_poses) > 0) r.poses.insert(r.poses.end(), final_poses.begin(), final_poses.end());
    if (budget_s >= 0.0 && SecondsSince(t_start) > budget_s) break;
  }
  r.busy_s += SecondsSince(t_start);
  if (!r.queue.empty()) return false;
  // Every message taken: the second run replaces the first.
  const std::string path = PathIn(o_.out_dir, "trajectory.tum");
  if (!r.run.writer->MoveTo(path)) throw std::runtime_error("cannot move the second run's trajectory to " + path);
  first_run_ = run_.estimator->Timings();
  // The tracker goes on in the second run, from the image it tracked last (same feature ids).
  if (run_.estimator->HasCamera()) r.run.estimator->AdoptTracker(run_.estimator->ReleaseTracker());
  pending_slots_.clear();
  run_ = std::move(r.run);  // the first run's estimator (and its front end thread) ends here
  if (poses) *poses = std::move(r.poses);
  log_.Info("time offsets: the second run has caught up after ",
            SecondsSince(r.started), " s (", r.busy_s,
            " s of it catching up) and replaces the first");
  rerun_.reset();
  ++restarts_;
  Repredict();
  return true;
}

Timing Session::MergedTimings() const {
  Timing t = RunTimings();
  std::vector<Timing::DegenerateSpan> spans;  // the ended runs' first, in order
  for (const Timing& e : ended_) {
    for (const auto& [name, s] : e.stage_s) t.stage_s[name] += s;
    t.windows += e.windows;
    t.lidar_factors += e.lidar_factors;
    t.imu_factors += e.imu_factors;
    t.solves += e.solves;
    t.solver_iterations += e.solver_iterations;
    t.unconverged += e.unconverged;
    t.failed_solves += e.failed_solves;
    t.still_windows += e.still_windows;
    t.images += e.images;
    t.visual_factors += e.visual_factors;
    t.visual_outliers += e.visual_outliers;
    t.imu_gyro_scale_sum += e.imu_gyro_scale_sum;
    t.imu_accel_scale_sum += e.imu_accel_scale_sum;
    t.imu_gyro_scale_max = std::max(t.imu_gyro_scale_max, e.imu_gyro_scale_max);
    t.imu_accel_scale_max = std::max(t.imu_accel_scale_max, e.imu_accel_scale_max);
    t.visual_unprojectable += e.visual_unprojectable;
    t.landmarks_triangulated += e.landmarks_triangulated;
    t.landmarks_lidar_depth += e.landmarks_lidar_depth;
    t.landmarks_persistent += e.landmarks_persistent;
    t.persistent_observations += e.persistent_observations;
    t.imu_gaps += e.imu_gaps;
    t.lidar_silent_windows += e.lidar_silent_windows;
    t.camera_silent_windows += e.camera_silent_windows;
    t.clock_skew_drops += e.clock_skew_drops;
    t.dynamic_held_back += e.dynamic_held_back;
    t.dynamic_removed += e.dynamic_removed;
    t.dynamic_window_points += e.dynamic_window_points;
    t.first_run_windows += e.first_run_windows;
    t.degenerate_windows += e.degenerate_windows;
    t.min_translation_ratio = std::min(t.min_translation_ratio, e.min_translation_ratio);
    spans.insert(spans.end(), e.degenerate_spans.begin(), e.degenerate_spans.end());
  }
  spans.insert(spans.end(), t.degenerate_spans.begin(), t.degenerate_spans.end());
  t.degenerate_spans = std::move(spans);
  t.resets = resets_;
  return t;
}

Timing Session::RunTimings() const {
  Timing t = run_.estimator->Timings();
  if (!first_run_) return t;
  // The first run's compute counts (it happened); its offsets up to the switch, the second's after.
  for (const auto& [name, s] : first_run_->stage_s) t.stage_s[name] += s;
  const int64_t switch_ns = first_run_->time_offsets.empty() ? 0 : first_run_->time_offsets.back().t_ns;
  std::vector<Timing::TimeOffsets> offsets = first_run_->time_offsets;
  for (const auto& row : t.time_offsets) {
    if (row.t_ns > switch_ns) offsets.push_back(row);
  }
  t.time_offsets = std::move(offsets);
  t.first_run_windows = first_run_->windows;
  t.restart_data_s = settled_data_s_;
  return t;
}

void Session::Repredict() {
  predictor_.Restart(run_.estimator->LatestState(), run_.estimator->ImuTimeOffset(), run_.estimator->Gravity());
}

double Session::DataSeconds() const {
  return data_s_before_ + (first_ns_ < 0 ? 0.0 : NsToSec(last_ns_ - first_ns_));
}

bool Session::SaveMap(const std::string& path) {
  CorrectMap(&run_);
  return run_.map.Save(path);
}

void Session::Finish(double processing_s) {
  if (finished_) return;
  finished_ = true;
  if (rerun_) CatchUp(-1.0);
  Estimator& est = *run_.estimator;
  est.FinishLoops();
  run_.writer->Write(est.TakeFinalPoses());
  run_.writer->Write(est.TakeRemainingPoses());
  if (options_.loop.enable) {
    // trajectory.tum holds the poses as they became final; this one the trajectory after every
    // loop correction (the paper's "w/ loop").
    TrajectoryWriter corrected(PathIn(o_.out_dir, "trajectory_loop.tum"));
    corrected.Write(est.CorrectedPoses());
    if (!corrected.Ok()) log_.Error("cannot write ", PathIn(o_.out_dir, "trajectory_loop.tum"));
    if (!WriteLoops(PathIn(o_.out_dir, "loops.csv"), est.Timings())) log_.Error("cannot write ", PathIn(o_.out_dir, "loops.csv"));
  }
  est.FlushKeyscans();
  AddKeyscans(&run_);
  const Timing timing = MergedTimings();
  WriteTiming(PathIn(o_.out_dir, "timing.json"), timing, processing_s, DataSeconds());
  if (!timing.time_offsets.empty() && !WriteTimeOffsets(PathIn(o_.out_dir, "time_offsets.csv"), timing)) {
    log_.Error("cannot write ", PathIn(o_.out_dir, "time_offsets.csv"));
  }
  std::ofstream(PathIn(o_.out_dir, "config_used.yaml")) << config_yaml_;
  if (!SaveMap(SegmentPath("map.pcd"))) log_.Error("cannot write ", SegmentPath("map.pcd"));
  log_.Info("wrote ", run_.writer->Count(), " poses, a map of ", run_.map.Size(), " points and the timing to ",
            o_.out_dir, "; ", timing.windows + timing.first_run_windows, " windows in ", processing_s, " s for ",
            DataSeconds(), " s of data");
}

}  // namespace clic::estimator
