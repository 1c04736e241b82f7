#include "clic/ros/clic_node.h"

#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/Odometry.h>
#include <sensor_msgs/point_cloud2_iterator.h>
#include <visualization_msgs/MarkerArray.h>

#include <algorithm>
#include <filesystem>
#include <limits>
#include <set>
#include <sstream>
#include <stdexcept>

#include "clic/common/options_loader.h"
#include "clic/estimator/options_io.h"
#include "clic/lidar/global_map.h"
#include "clic/ros/image_conversion.h"
#include "clic/ros/rosconsole_sink.h"
#include "clic/ros/time_conversions.h"

namespace clic::ros_shell {
namespace {

using Clock = std::chrono::steady_clock;

/// Private parameters that belong to the node itself, not to the config.
const std::set<std::string> kNodeParams = {"config_file", "out", "setup", "idle_timeout"};

/// YAML text of a ROS parameter value (for a config override).
std::string ToYaml(const XmlRpc::XmlRpcValue& v) {
  std::ostringstream os;
  switch (v.getType()) {
    case XmlRpc::XmlRpcValue::TypeBoolean: return static_cast<bool>(v) ? "true" : "false";
    case XmlRpc::XmlRpcValue::TypeInt: return std::to_string(static_cast<int>(v));
    case XmlRpc::XmlRpcValue::TypeDouble: os.precision(17); os << static_cast<double>(v); return os.str();
    case XmlRpc::XmlRpcValue::TypeString: return static_cast<std::string>(v);
    case XmlRpc::XmlRpcValue::TypeArray: {
      os << "[";
      for (int i = 0; i < v.size(); ++i) os << (i ? ", " : "") << ToYaml(v[i]);
      os << "]";
      return os.str();
    }
    default: throw std::runtime_error("unsupported parameter type for a config override");
  }
}

/// Every private parameter other than the node's own as "dotted.key=value".
std::vector<std::string> ParamOverrides(const ros::NodeHandle& pnh) {
  std::vector<std::string> names, out;
  ros::param::getParamNames(names);
  const std::string prefix = pnh.getNamespace() + "/";
  for (const std::string& name : names) {
    if (name.rfind(prefix, 0) != 0) continue;
    std::string key = name.substr(prefix.size());
    if (kNodeParams.count(key)) continue;
    XmlRpc::XmlRpcValue value;
    if (!ros::param::get(name, value)) continue;
    std::replace(key.begin(), key.end(), '/', '.');
    out.push_back(key + "=" + ToYaml(value));
  }
  return out;
}

sensor_msgs::PointCloud2 ToCloud(const std::vector<Eigen::Vector3f>& points, const std::string& frame, const ros::Time& stamp) {
  sensor_msgs::PointCloud2 cloud;
  cloud.header.frame_id = frame;
  cloud.header.stamp = stamp;
  sensor_msgs::PointCloud2Modifier modifier(cloud);
  modifier.setPointCloud2FieldsByString(1, "xyz");
  modifier.resize(points.size());
  sensor_msgs::PointCloud2Iterator<float> x(cloud, "x"), y(cloud, "y"), z(cloud, "z");
  for (const Eigen::Vector3f& p : points) {
    *x = p.x(), *y = p.y(), *z = p.z();
    ++x, ++y, ++z;
  }
  return cloud;
}

geometry_msgs::TransformStamped ToTransform(const Eigen::Isometry3d& T, const std::string& parent, const std::string& child,
                                            const ros::Time& stamp) {
  geometry_msgs::TransformStamped t;
  t.header.stamp = stamp;
  t.header.frame_id = parent;
  t.child_frame_id = child;
  const Eigen::Quaterniond q(T.linear());
  t.transform.translation.x = T.translation().x();
  t.transform.translation.y = T.translation().y();
  t.transform.translation.z = T.translation().z();
  t.transform.rotation.x = q.x();
  t.transform.rotation.y = q.y();
  t.transform.rotation.z = q.z();
  t.transform.rotation.w = q.w();
  return t;
}

geometry_msgs::PoseStamped ToPoseStamped(const spline::TimedPose& p, const std::string& frame) {
  geometry_msgs::PoseStamped ps;
  ps.header.frame_id = frame;
  ps.header.stamp = FromNs(p.t_ns);
  ps.pose.position.x = p.p_w_b.x();
  ps.pose.position.y = p.p_w_b.y();
  ps.pose.position.z = p.p_w_b.z();
  ps.pose.orientation.x = p.q_w_b.x();
  ps.pose.orientation.y = p.q_w_b.y();
  ps.pose.orientation.z = p.q_w_b.z();
  ps.pose.orientation.w = p.q_w_b.w();
  return ps;
}

nav_msgs::Odometry ToOdometry(const estimator::Estimator::State& s, const Eigen::Vector3d& w_body, const NodeOptions& o) {
  nav_msgs::Odometry odom;
  odom.header.stamp = FromNs(s.t_ns);
  odom.header.frame_id = o.odom_frame;
  odom.child_frame_id = o.base_frame;
  odom.pose.pose.position.x = s.p_w_i.x();
  odom.pose.pose.position.y = s.p_w_i.y();
  odom.pose.pose.position.z = s.p_w_i.z();
  odom.pose.pose.orientation.x = s.q_w_i.x();
  odom.pose.pose.orientation.y = s.q_w_i.y();
  odom.pose.pose.orientation.z = s.q_w_i.z();
  odom.pose.pose.orientation.w = s.q_w_i.w();
  const Eigen::Vector3d v_body = s.q_w_i.conjugate() * s.v_w;  // REP-105: twist in the child frame
  odom.twist.twist.linear.x = v_body.x();
  odom.twist.twist.linear.y = v_body.y();
  odom.twist.twist.linear.z = v_body.z();
  odom.twist.twist.angular.x = w_body.x();
  odom.twist.twist.angular.y = w_body.y();
  odom.twist.twist.angular.z = w_body.z();
  return odom;
}

}  // namespace

NodeOptions LoadNodeOptions(const Config& cfg, const SensorSetup& setup) {
  NodeOptions o;
  LoadOptions(cfg, "ros", &o);
  o.lidar_frames = setup.lidar_frames;
  return o;
}


ClicNode::ClicNode(ros::NodeHandle nh, ros::NodeHandle pnh)
    : nh_(nh), pnh_(pnh), log_(MakeRosLogger(LogLevel::kInfo)) {
  std::string config_file, setup;
  if (!pnh_.getParam("config_file", config_file)) throw std::runtime_error("missing private parameter ~config_file");
  pnh_.param<std::string>("setup", setup, "");
  pnh_.param<std::string>("out", out_dir_, (std::filesystem::temp_directory_path() / "clic").string());
  Config cfg = Config::FromFile(config_file);
  cfg.ApplyOverrides(ParamOverrides(pnh_));
  setup_ = LoadSensorSetup(cfg);
  const estimator::EstimatorOptions options = estimator::LoadEstimatorOptions(cfg);
  estimator::SessionOptions session = estimator::LoadSessionOptions(cfg, out_dir_);
  node_ = LoadNodeOptions(cfg, setup_);
  // The launch files name the setup: a mismatch with the config is a user error worth stopping on.
  if (!setup.empty()) {
    const bool wants_camera = setup.rfind("clic", 0) == 0;
    const size_t wants_lidars = setup.back() == '2' ? 2 : 1;
    if (wants_camera != options.camera.has_value() || wants_lidars != options.lidars.size()) {
      throw std::runtime_error("setup '" + setup + "' needs " + std::to_string(wants_lidars) + " LiDAR(s) and " +
                               (wants_camera ? "a camera" : "no camera") + ", but " + config_file + " configures " +
                               std::to_string(options.lidars.size()) + " LiDAR(s) and " +
                               (options.camera ? "a camera" : "no camera"));
    }
  }
  cfg.WarnUnused(log_);
  // The whole effective config at debug level (rosconsole's clic logger); it is written to
  // config_used.yaml in the output folder as well.
  log_.Info("config ", config_file, " (the effective values at debug level and in ", out_dir_, "/config_used.yaml)");
  log_.Debug("effective config (", config_file, "):\n", cfg.EffectiveYaml());
  // estimator.time_offset_rerun: the second run catches up in slices of the message callbacks, so
  // that messages keep flowing (and the first run keeps publishing) meanwhile.
  session.rerun_slice_s = 0.02;
  session_ = std::make_unique<estimator::Session>(options, session, cfg.EffectiveYaml(), log_);
  for (const auto& l : setup_.lidars) converters_.emplace_back(l, log_);
  const int sources = 1 + static_cast<int>(setup_.lidars.size()) + (setup_.camera_topic.empty() ? 0 : 1);
  // A bag played in a loop: the cache releases the old pass before ordering the new one, and the
  // Session starts a new segment (health.time_jump_back_s).
  cache_ = std::make_unique<MessageCache<Item>>(sources, SecToNs(node_.cache_delay_s), SecToNs(2.0),
                                                SecToNs(options.health.time_jump_back_s));
  odom_pub_ = pnh_.advertise<nav_msgs::Odometry>("odometry", 200);
  window_odom_pub_ = pnh_.advertise<nav_msgs::Odometry>("window_odometry", 20);
  path_pub_ = pnh_.advertise<nav_msgs::Path>("path", 2, true);
  scan_pub_ = pnh_.advertise<sensor_msgs::PointCloud2>("scan", 2);
  map_pub_ = pnh_.advertise<sensor_msgs::PointCloud2>("local_map", 1, true);
  loops_pub_ = pnh_.advertise<visualization_msgs::MarkerArray>("loops", 1, true);
  // One message a window while degenerate: a queue that keeps a slow listener from missing any.
  degeneracy_pub_ = pnh_.advertise<visualization_msgs::Marker>("degeneracy", 100, true);
  imu_sub_ = nh_.subscribe(setup_.imu_topic, 2000, &ClicNode::OnImu, this, ros::TransportHints().tcpNoDelay());
  for (size_t i = 0; i < setup_.lidar_topics.size(); ++i) {
    lidar_subs_.push_back(nh_.subscribe<sensor_msgs::PointCloud2>(
        setup_.lidar_topics[i], 20, [this, i](const sensor_msgs::PointCloud2::ConstPtr& m) { OnCloud(static_cast<int>(i), m); }));
  }
  if (!setup_.camera_topic.empty()) {
    landmarks_pub_ = pnh_.advertise<sensor_msgs::PointCloud2>("landmarks", 2);
    tracked_pub_ = pnh_.advertise<sensor_msgs::Image>("tracked_image", 2);
    if (setup_.camera_compressed) {
      image_sub_ = nh_.subscribe(setup_.camera_topic, 20, &ClicNode::OnCompressedImage, this);
    } else {
      image_sub_ = nh_.subscribe(setup_.camera_topic, 20, &ClicNode::OnImage, this);
    }
  }
  save_map_srv_ = pnh_.advertiseService("save_map", &ClicNode::SaveMap, this);
  map_timer_ = nh_.createTimer(ros::Duration(node_.map_publish_period_s), &ClicNode::PublishMap, this);
  path_.header.frame_id = node_.odom_frame;
  SendStaticTransforms(options);
  log_.Info("clic_node: IMU on ", setup_.imu_topic, ", ", setup_.lidar_topics.size(), " LiDAR(s)",
            setup_.camera_topic.empty() ? std::string() : ", camera on " + setup_.camera_topic, "; writing to ", out_dir_);
}

ClicNode::~ClicNode() { Finish(); }

void ClicNode::SendStaticTransforms(const estimator::EstimatorOptions& options) {
  std::vector<geometry_msgs::TransformStamped> t;
  t.push_back(ToTransform(Eigen::Isometry3d::Identity(), node_.map_frame, node_.odom_frame, ros::Time(0)));
  for (size_t i = 0; i < options.lidars.size(); ++i) {
    t.push_back(ToTransform(options.lidars[i].T_imu_lidar, node_.base_frame, node_.lidar_frames[i], ros::Time(0)));
  }
  if (options.camera) t.push_back(ToTransform(options.camera->T_imu_cam, node_.base_frame, setup_.camera_frame, ros::Time(0)));
  static_tf_.sendTransform(t);
}

void ClicNode::OnImu(const sensor_msgs::Imu::ConstPtr& msg) {
  const auto t0 = Clock::now();
  last_message_ = t0;
  received_ = true;
  ImuSample s;
  std::string error;
  if (!ConvertImu(*msg, &s, &error)) {
    log_.LogOnce(LogLevel::kWarn, "imu:" + error, "IMU message skipped: " + error);
    return;
  }
  cache_->Push(0, s.t_ns, s);
  Drain(false);
  busy_s_ += std::chrono::duration<double>(Clock::now() - t0).count();
}

void ClicNode::OnCloud(int lidar, const sensor_msgs::PointCloud2::ConstPtr& msg) {
  const auto t0 = Clock::now();
  last_message_ = t0;
  received_ = true;
  LidarScan scan;
  std::string error;
  if (converters_[lidar].Convert(*msg, &scan, &error)) {
    const int64_t key = scan.end_ns;
    cache_->Push(1 + lidar, key, std::move(scan));
    Drain(false);
  }
  busy_s_ += std::chrono::duration<double>(Clock::now() - t0).count();
}

void ClicNode::OnImage(const sensor_msgs::Image::ConstPtr& msg) {
  Image image;
  std::string error;
  if (!ConvertImage(*msg, &image, &error)) {
    log_.LogOnce(LogLevel::kWarn, "image:" + error, "image skipped: " + error);
    return;
  }
  PushImage(std::move(image));
}

void ClicNode::OnCompressedImage(const sensor_msgs::CompressedImage::ConstPtr& msg) {
  Image image;
  std::string error;
  if (!ConvertCompressedImage(*msg, &image, &error)) {
    log_.LogOnce(LogLevel::kWarn, "image:" + error, "compressed image skipped: " + error);
    return;
  }
  PushImage(std::move(image));
}

void ClicNode::PushImage(Image image) {
  const auto t0 = Clock::now();
  last_message_ = t0;
  received_ = true;
  const int64_t key = image.t_ns;
  cache_->Push(1 + static_cast<int>(setup_.lidars.size()), key, std::move(image));
  Drain(false);
  busy_s_ += std::chrono::duration<double>(Clock::now() - t0).count();
}

void ClicNode::PublishVisual(const Image& image) {
  if (tracked_pub_.getNumSubscribers() == 0) return;
  recent_images_.push_back(image);
  while (recent_images_.size() > 16) recent_images_.pop_front();
  const visual::TrackedFrame& frame = session_->LastTrackedFrame();
  if (frame.t_ns <= drawn_ns_) return;
  for (const Image& im : recent_images_) {
    if (im.t_ns != frame.t_ns) continue;
    sensor_msgs::Image msg = DrawTrackedImage(im, frame);
    msg.header.frame_id = setup_.camera_frame;
    tracked_pub_.publish(msg);
    drawn_ns_ = frame.t_ns;
    break;
  }
}

void ClicNode::Drain(bool flush) {
  for (Item& item : flush ? cache_->Flush() : cache_->Pop()) {
    if (auto* imu = std::get_if<ImuSample>(&item)) {
      session_->AddImu(*imu);
      PublishWindow(session_->Process());
      PublishPredicted(*imu);
    } else if (auto* scan = std::get_if<LidarScan>(&item)) {
      session_->AddScan(*scan);
      PublishWindow(session_->Process());
    } else {
      const Image& image = std::get<Image>(item);
      session_->AddImage(image);
      PublishWindow(session_->Process());
      PublishVisual(image);
    }
  }
}

void ClicNode::PublishPredicted(const ImuSample& imu) {
  const auto& x = session_->Predicted();
  if (!x || session_->PredictedStamp() != imu.t_ns) return;
  const ros::Time stamp = FromNs(x->t_ns);
  const Eigen::Isometry3d T = Eigen::Translation3d(x->p_w_i) * x->q_w_i;
  tf_.sendTransform(ToTransform(T, node_.odom_frame, node_.base_frame, stamp));
  if (node_.publish_imu_rate_odometry) odom_pub_.publish(ToOdometry(*x, imu.gyro - x->gyro_bias, node_));
}

void ClicNode::PublishWindow(const estimator::Session::Update& u) {
  // The run started again (time offsets), or a new segment (time went back, or a static
  // initialization after a divergence: a new world frame): its path replaces the old one.
  if (u.restarted || u.new_segment) path_.poses.clear();
  if (!u.newest) return;
  const estimator::Estimator::State& state = *u.newest;
  newest_state_ns_ = state.t_ns;
  window_odom_pub_.publish(ToOdometry(state, u.angular_velocity, node_));
  for (const spline::TimedPose& p : u.final_poses) {
    if (path_.poses.empty() || p.t_ns - ToNs(path_.poses.back().header.stamp) >= 100000000) {  // 10 Hz path
      path_.poses.push_back(ToPoseStamped(p, node_.odom_frame));
    }
  }
  if (u.loop_applied) PublishLoops();
  PublishDegeneracy(u);
  path_.header.stamp = FromNs(state.t_ns);
  path_pub_.publish(path_);
  if (session_->LastScanEndNs() != published_scan_end_ && scan_pub_.getNumSubscribers() > 0) {
    std::vector<Eigen::Vector3f> pts;
    for (const Eigen::Vector3d& p : session_->LastScanWorld()) pts.push_back(p.cast<float>());
    scan_pub_.publish(ToCloud(pts, node_.odom_frame, FromNs(session_->LastScanEndNs())));
  }
  published_scan_end_ = session_->LastScanEndNs();
  if (session_->HasCamera() && landmarks_pub_.getNumSubscribers() > 0) {
    std::vector<Eigen::Vector3f> pts;
    for (const Eigen::Vector3d& p : session_->Landmarks()) pts.push_back(p.cast<float>());
    landmarks_pub_.publish(ToCloud(pts, node_.odom_frame, FromNs(state.t_ns)));
  }
}

void ClicNode::PublishDegeneracy(const estimator::Session::Update& u) {
  if (!u.degenerate_axis && !degeneracy_shown_) return;
  visualization_msgs::Marker line;
  line.header.frame_id = node_.odom_frame;
  line.header.stamp = FromNs(u.newest->t_ns);
  line.ns = "degenerate_direction";
  line.id = 0;
  degeneracy_shown_ = u.degenerate_axis.has_value();
  if (!u.degenerate_axis) {
    line.action = visualization_msgs::Marker::DELETE;
    degeneracy_pub_.publish(line);
    return;
  }
  line.type = visualization_msgs::Marker::LINE_LIST;
  line.action = visualization_msgs::Marker::ADD;
  line.pose.orientation.w = 1.0;
  line.scale.x = 0.15;
  line.color.r = 1.0;
  line.color.g = 0.3;
  line.color.a = 0.9;
  for (const double s : {-5.0, 5.0}) {  // 10 m through the newest position
    const Eigen::Vector3d p = u.newest->p_w_i + s * *u.degenerate_axis;
    geometry_msgs::Point q;
    q.x = p.x();
    q.y = p.y();
    q.z = p.z();
    line.points.push_back(q);
  }
  degeneracy_pub_.publish(line);
}

void ClicNode::PublishLoops() {
  // A loop moved the past: the path again from the corrected trajectory (10 Hz), and every
  // loop so far as a line between its two keyscans, with a point at each end.
  path_.poses.clear();
  int64_t last_ns = std::numeric_limits<int64_t>::min();
  for (const spline::TimedPose& p : session_->CorrectedPoses()) {
    if (p.t_ns - last_ns < 100000000) continue;
    last_ns = p.t_ns;
    path_.poses.push_back(ToPoseStamped(p, node_.odom_frame));
  }
  visualization_msgs::MarkerArray markers;
  visualization_msgs::Marker lines, ends;
  lines.header.frame_id = ends.header.frame_id = node_.odom_frame;
  lines.header.stamp = ends.header.stamp = ros::Time::now();
  lines.ns = "loop_edges";
  ends.ns = "loop_ends";
  lines.type = visualization_msgs::Marker::LINE_LIST;
  ends.type = visualization_msgs::Marker::SPHERE_LIST;
  lines.action = ends.action = visualization_msgs::Marker::ADD;
  lines.pose.orientation.w = ends.pose.orientation.w = 1.0;
  lines.scale.x = 0.1;
  ends.scale.x = ends.scale.y = ends.scale.z = 0.5;
  lines.color.r = ends.color.r = 1.0;
  lines.color.g = ends.color.g = 0.2;
  lines.color.a = ends.color.a = 1.0;
  for (const auto& l : session_->Loops()) {
    for (const Eigen::Vector3d& p : {l.p_current, l.p_match}) {
      geometry_msgs::Point g;
      g.x = p.x();
      g.y = p.y();
      g.z = p.z();
      lines.points.push_back(g);
      ends.points.push_back(g);
    }
  }
  markers.markers = {lines, ends};
  loops_pub_.publish(markers);
}

void ClicNode::PublishMap(const ros::TimerEvent&) {
  if (map_pub_.getNumSubscribers() == 0 || !session_->Initialized()) return;
  lidar::GlobalMap filtered(node_.map_publish_voxel, 2000000);
  std::vector<Eigen::Vector3d> pts;
  for (const Eigen::Vector3f& p : session_->LocalMapPoints()) pts.push_back(p.cast<double>());
  filtered.Add(pts);
  map_pub_.publish(ToCloud(filtered.Points(), node_.odom_frame,
                           newest_state_ns_ >= 0 ? FromNs(newest_state_ns_) : ros::Time::now()));
}

bool ClicNode::SaveMap(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
  const std::string path = (std::filesystem::path(out_dir_) / "map.pcd").string();
  res.success = session_->SaveMap(path);
  res.message = (res.success ? "wrote " : "cannot write ") + path + " (" + std::to_string(session_->GlobalMap().Size()) +
                " points)";
  log_.Info(res.message);
  return true;
}

void ClicNode::Finish() {
  if (finished_ || !session_) return;
  finished_ = true;
  Drain(true);
  session_->Finish(busy_s_);
  const std::string status = session_->StartupStatus();
  if (!status.empty() && session_->Resets().empty()) log_.Warn("no trajectory: ", status);
}

}  // namespace clic::ros_shell
