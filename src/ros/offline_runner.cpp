#include "clic/ros/offline_runner.h"

#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/PointCloud2.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <set>
#include <unistd.h>

#include "clic/estimator/options_io.h"
#include "clic/estimator/session.h"
#include "clic/ros/image_conversion.h"
#include "clic/ros/sensor_setup.h"
#include "clic/ros/pointcloud_conversion.h"
#include "clic/ros/time_conversions.h"

namespace clic::ros_shell {
namespace {

using Clock = std::chrono::steady_clock;

/// The topics of the config that the bag does not carry (empty if all are there).
std::vector<std::string> MissingTopics(rosbag::Bag& bag, const std::vector<std::string>& topics,
                                       std::vector<std::string>* present) {
  rosbag::View all(bag);
  std::set<std::string> in_bag;
  for (const rosbag::ConnectionInfo* c : all.getConnections()) in_bag.insert(c->topic);
  present->assign(in_bag.begin(), in_bag.end());
  std::vector<std::string> missing;
  for (const std::string& t : topics) {
    if (!in_bag.count(t)) missing.push_back(t);
  }
  return missing;
}

/// Converts one message and hands it to the estimator; bad messages are logged once per cause.
void Dispatch(const rosbag::MessageInstance& m, const SensorSetup& setup, std::vector<PointCloudConverter>* converters,
              estimator::Session* session, const Logger& log) {
  std::string error;
  if (m.getTopic() == setup.imu_topic) {
    const auto msg = m.instantiate<sensor_msgs::Imu>();
    ImuSample s;
    if (!msg || !ConvertImu(*msg, &s, &error)) {
      log.LogOnce(LogLevel::kWarn, "imu:" + error, "IMU message on " + m.getTopic() + " skipped: " +
                  (msg ? error : std::string("not a sensor_msgs/Imu")));
      return;
    }
    session->AddImu(s);
    return;
  }
  if (m.getTopic() == setup.camera_topic) {
    Image image;
    bool ok = false;
    if (const auto raw = m.instantiate<sensor_msgs::Image>()) ok = ConvertImage(*raw, &image, &error);
    else if (const auto jpeg = m.instantiate<sensor_msgs::CompressedImage>()) ok = WrapCompressedImage(*jpeg, &image, &error);  // decoded by the estimator
    else error = "not a sensor_msgs/Image or sensor_msgs/CompressedImage";
    if (!ok) {
      log.LogOnce(LogLevel::kWarn, "image:" + error, "image on " + m.getTopic() + " skipped: " + error);
      return;
    }
    session->AddImage(image);
    return;
  }
  const int lidar = setup.LidarIndex(m.getTopic());
  if (lidar < 0) return;
  const auto msg = m.instantiate<sensor_msgs::PointCloud2>();
  if (!msg) {
    log.LogOnce(LogLevel::kWarn, "type:" + m.getTopic(), m.getTopic() + " is not a sensor_msgs/PointCloud2: skipped");
    return;
  }
  LidarScan scan;
  if (!(*converters)[lidar].Convert(*msg, &scan, &error)) return;  // the converter logs once per cause
  session->AddScan(scan);
}

/// Progress on stderr about once a second: share of the bag, data seconds, real-time factor.
class Progress {
 public:
  Progress(bool enabled, double bag_span_s) : enabled_(enabled), tty_(isatty(fileno(stderr))), span_(bag_span_s) {}
  /// On a terminal the line rewrites itself every second; in a log it is a line every 10 s.
  void Update(double data_s, double wall_s, bool force = false) {
    if (!enabled_ || (!force && wall_s - last_ < (tty_ ? 1.0 : 10.0))) return;
    last_ = wall_s;
    std::fprintf(stderr, "%sclic_offline: %5.1f %% of the bag, %.1f s of data, real-time factor %.3f%s",
                 tty_ ? "\r" : "", span_ > 0 ? 100.0 * std::min(1.0, data_s / span_) : 0.0, data_s,
                 data_s > 0 ? wall_s / data_s : 0.0, tty_ ? "   " : "\n");
    if (force && tty_) std::fprintf(stderr, "\n");
  }

 private:
  bool enabled_, tty_;
  double span_;
  double last_ = -1.0;
};

}  // namespace

int RunOffline(const OfflineOptions& o, const Logger& log, const std::atomic<bool>* stop) {
  std::optional<SensorSetup> setup;
  std::optional<estimator::EstimatorOptions> options;
  std::optional<estimator::SessionOptions> session_options;
  std::optional<Config> cfg;
  try {
    cfg = Config::FromFile(o.config_file);
    cfg->ApplyOverrides(o.overrides);
    setup = LoadSensorSetup(*cfg);
    options = estimator::LoadEstimatorOptions(*cfg);
    session_options = estimator::LoadSessionOptions(*cfg, o.out_dir);
  } catch (const ConfigError& e) {
    log.Error(e.what());
    return 2;
  }
  cfg->WarnUnused(log);
  if (o.verbose) {
    log.Info("effective config:\n", cfg->EffectiveYaml());
  } else {
    log.Info("config ", o.config_file, o.overrides.empty() ? "" : " with " + std::to_string(o.overrides.size()) + " --set",
             "; the effective values go to ", o.out_dir, "/config_used.yaml (--verbose prints them)");
  }

  rosbag::Bag bag;
  try {
    bag.open(o.bag_file, rosbag::bagmode::Read);
  } catch (const rosbag::BagException& e) {
    log.Error("cannot read bag ", o.bag_file, ": ", e.what());
    return 2;
  }
  std::vector<std::string> present;
  const auto missing = MissingTopics(bag, setup->Topics(), &present);
  if (!missing.empty()) {
    std::string list, have;
    for (const auto& t : missing) list += " " + t;
    for (const auto& t : present) have += " " + t;
    log.Error("bag ", o.bag_file, " has no messages on:", list, " (it has:", have, ")");
    return 2;
  }
  rosbag::View probe(bag);
  const ros::Time begin = probe.getBeginTime() + ros::Duration(o.start_s);
  const ros::Time end = o.duration_s >= 0.0 ? begin + ros::Duration(o.duration_s) : probe.getEndTime();
  rosbag::View view(bag, rosbag::TopicQuery(setup->Topics()), begin, end);

  std::optional<estimator::Session> session;
  try {
    session.emplace(*options, *session_options, cfg->EffectiveYaml(), log);
  } catch (const std::exception& e) {
    log.Error(e.what());
    return 2;
  }
  std::vector<PointCloudConverter> converters;
  for (size_t i = 0; i < setup->lidars.size(); ++i) converters.emplace_back(setup->lidars[i], log);
  Progress progress(o.progress, (end - begin).toSec());
  const auto t_start = Clock::now();
  for (const rosbag::MessageInstance& m : view) {
    if (stop && stop->load()) {
      log.Warn("interrupted: writing the results so far");
      break;
    }
    Dispatch(m, *setup, &converters, &*session, log);
    session->Process();
    progress.Update(session->DataSeconds(), std::chrono::duration<double>(Clock::now() - t_start).count());
  }
  const double wall = std::chrono::duration<double>(Clock::now() - t_start).count();
  progress.Update(session->DataSeconds(), wall, true);
  session->Finish(wall);
  // 3: no window was solved (a run that started over counts its earlier segments), and why.
  const std::string status = session->StartupStatus();
  if (status.empty() || !session->Resets().empty()) return 0;
  log.Error("no trajectory: ", status);
  return 3;
}

}  // namespace clic::ros_shell
