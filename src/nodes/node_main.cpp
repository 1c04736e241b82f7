// clic_node: the live estimator (see include/clic/ros/clic_node.h). Ctrl-C (SIGINT), SIGTERM or
// ~idle_timeout seconds without messages after data end the run; every output is written then.
#include <ros/ros.h>

#include <atomic>
#include <csignal>

#include "clic/common/config.h"
#include "clic/ros/clic_node.h"
#include "clic/ros/heap_policy.h"

namespace {

std::atomic<bool> g_stop{false};  // set by the signal handler: the one thing it may touch

void OnSignal(int) { g_stop = true; }

}  // namespace

int main(int argc, char** argv) {
  clic::ros_shell::RetainFreedMemory();
  ros::init(argc, argv, "clic", ros::init_options::NoSigintHandler);
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  ros::NodeHandle nh, pnh("~");
  double idle_timeout = 0.0;  // s; 0: run until stopped
  pnh.param("idle_timeout", idle_timeout, 0.0);
  std::unique_ptr<clic::ros_shell::ClicNode> node;
  try {
    node = std::make_unique<clic::ros_shell::ClicNode>(nh, pnh);
  } catch (const std::exception& e) {
    ROS_FATAL("clic_node: %s", e.what());
    return 1;
  }
  ros::WallRate idle(200.0);  // wall time: with use_sim_time the clock stops when the bag ends
  while (ros::ok() && !g_stop) {
    ros::spinOnce();
    const double quiet = std::chrono::duration<double>(std::chrono::steady_clock::now() - node->LastMessage()).count();
    if (idle_timeout > 0.0 && node->ReceivedData() && quiet > idle_timeout) {
      ROS_INFO("clic_node: no message for %.1f s: finishing", quiet);
      break;
    }
    idle.sleep();
  }
  node->Finish();
  ros::shutdown();
  return 0;
}
