// clic_offline: runs the estimator on a bag as fast as the CPU allows.
//   rosrun clic clic_offline --config FILE --bag FILE --out DIR [--start S] [--duration S] [--set key=value ...]
#include <csignal>
#include <iostream>

#include "clic/common/cli.h"
#include "clic/ros/offline_runner.h"
#include "clic/ros/heap_policy.h"

namespace {

std::atomic<bool> g_stop{false};  // set by SIGINT/SIGTERM: the one thing a signal handler may touch

void OnSignal(int) { g_stop = true; }

}  // namespace

int main(int argc, char** argv) {
  clic::ros_shell::RetainFreedMemory();
  clic::ArgParser p("clic_offline", "Runs the continuous-time LiDAR-inertial estimator on a bag.");
  p.Option("config", "config file (config/<dataset>/<setup>.yaml)", {}, true);
  p.Option("bag", "bag to read", {}, true);
  p.Option("out", "output folder: trajectory.tum, timing.json, config_used.yaml", {}, true);
  p.Option("start", "skip this many seconds of the bag", std::string("0"));
  p.Option("duration", "process at most this many seconds (-1: all)", std::string("-1"));
  p.Repeated("set", "override a config option: dotted.key=value");
  p.Flag("quiet", "no progress line");
  p.Flag("verbose", "print the effective config (every option's value)");
  std::string error;
  clic::ros_shell::OfflineOptions o;
  if (!p.Parse(argc, argv, &error) || (!p.HelpRequested() && (!p.GetDouble("start", &o.start_s, &error) ||
                                                              !p.GetDouble("duration", &o.duration_s, &error)))) {
    std::cerr << "clic_offline: " << error << "\n\n" << p.Usage();
    return 2;
  }
  if (p.HelpRequested()) {
    std::cout << p.Usage();
    return 0;
  }
  o.config_file = p.Get("config");
  o.bag_file = p.Get("bag");
  o.out_dir = p.Get("out");
  o.overrides = p.All("set");
  o.progress = !p.FlagSet("quiet");
  o.verbose = p.FlagSet("verbose");
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  return clic::ros_shell::RunOffline(o, clic::Logger(), &g_stop);
}
