#include "clic/estimator/session.h"

#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace clic::estimator {
namespace {

std::string PathIn(const std::string& dir, const char* name) { return (std::filesystem::path(dir) / name).string(); }

std::string MakeOutDir(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create the output folder " + dir + ": " + ec.message());
  return dir;
}

/// One IMU step of the state (bias-corrected rate and specific force, the estimated world gravity).
void Propagate(const ImuSample& s, const Eigen::Vector3d& gravity, Estimator::State* x) {
  const double dt = NsToSec(s.t_ns - x->t_ns);
  if (dt <= 0.0) return;
  const Eigen::Vector3d a = x->q_w_i * (s.accel - x->accel_bias) + gravity;
  x->p_w_i += x->v_w * dt + 0.5 * a * dt * dt;
  x->v_w += a * dt;
  x->q_w_i = (x->q_w_i * so3::Exp(((s.gyro - x->gyro_bias) * dt).eval())).normalized();
  x->t_ns = s.t_ns;
}

}  // namespace

Session::Session(const EstimatorOptions& options, const SessionOptions& session, const std::string& effective_config,
                 Logger logger)
    : o_(session),
      log_(std::move(logger)),
      config_yaml_(effective_config),
      estimator_(options, log_),
      writer_(PathIn(MakeOutDir(session.out_dir), "trajectory.tum")),
      global_map_(session.map_voxel, static_cast<size_t>(session.max_map_points)) {
  if (!writer_.Ok()) throw std::runtime_error("cannot write " + PathIn(o_.out_dir, "trajectory.tum"));
  std::ofstream(PathIn(o_.out_dir, "config_used.yaml")) << config_yaml_;
}

Session::~Session() = default;

void Session::AddImu(const ImuSample& s) {
  if (first_ns_ < 0) first_ns_ = s.t_ns;
  last_ns_ = std::max(last_ns_, s.t_ns);
  estimator_.AddImu(s);
  if (predicted_ && s.t_ns > predicted_->t_ns) {
    recent_imu_.push_back(s);
    Propagate(s, estimator_.Gravity(), &*predicted_);
  }
}

void Session::AddScan(const LidarScan& scan) {
  if (first_ns_ < 0) first_ns_ = scan.start_ns;
  last_ns_ = std::max(last_ns_, scan.end_ns);
  estimator_.AddScan(scan);
}

void Session::AddImage(const Image& image) {
  if (first_ns_ < 0) first_ns_ = image.t_ns;
  last_ns_ = std::max(last_ns_, image.t_ns);
  estimator_.AddImage(image);
}

int Session::Process() {
  const int solved = estimator_.Process();
  if (solved == 0) return 0;
  last_final_ = estimator_.TakeFinalPoses();
  writer_.Write(last_final_);
  for (const auto& keyscan : estimator_.TakeNewKeyscans()) {
    if (!global_map_.Add(keyscan) && global_map_.Full()) {
      log_.LogOnce(LogLevel::kWarn, "global-map-full", "the global map reached its cap of " +
                   std::to_string(o_.max_map_points) + " points; later keyscans are not saved in map.pcd");
    }
  }
  Repredict();
  return solved;
}

void Session::Repredict() {
  predicted_ = estimator_.LatestState();
  if (!predicted_) return;
  while (!recent_imu_.empty() && recent_imu_.front().t_ns <= predicted_->t_ns) recent_imu_.pop_front();
  for (const ImuSample& s : recent_imu_) Propagate(s, estimator_.Gravity(), &*predicted_);
}

double Session::DataSeconds() const { return first_ns_ < 0 ? 0.0 : NsToSec(last_ns_ - first_ns_); }

bool Session::SaveMap(const std::string& path) const { return lidar::WritePcd(path, global_map_.Points()); }

void Session::Finish(double processing_s) {
  if (finished_) return;
  finished_ = true;
  writer_.Write(estimator_.TakeFinalPoses());
  writer_.Write(estimator_.TakeRemainingPoses());
  for (const auto& keyscan : estimator_.TakeNewKeyscans()) global_map_.Add(keyscan);
  WriteTiming(PathIn(o_.out_dir, "timing.json"), estimator_.Timings(), processing_s, DataSeconds());
  if (!estimator_.Timings().time_offsets.empty() &&
      !WriteTimeOffsets(PathIn(o_.out_dir, "time_offsets.csv"), estimator_.Timings())) {
    log_.Error("cannot write ", PathIn(o_.out_dir, "time_offsets.csv"));
  }
  std::ofstream(PathIn(o_.out_dir, "config_used.yaml")) << config_yaml_;
  if (!SaveMap(PathIn(o_.out_dir, "map.pcd"))) log_.Error("cannot write ", PathIn(o_.out_dir, "map.pcd"));
  log_.Info("wrote ", writer_.Count(), " poses, a map of ", global_map_.Size(), " points and the timing to ", o_.out_dir,
            "; ", estimator_.Timings().windows, " windows in ", processing_s, " s for ", DataSeconds(), " s of data");
}

}  // namespace clic::estimator
