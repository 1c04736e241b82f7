// Every shipped config loads as clic_offline and clic_node load it, with no unknown key, and
// docs/configuration.md is what clic_options_doc prints from the options' declarations.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "clic/common/config.h"
#include "clic/estimator/options_io.h"
#include "clic/ros/clic_node.h"
#include "clic/ros/sensor_setup.h"

namespace clic {
namespace {

std::vector<std::string> ShippedConfigs() {
  std::vector<std::string> out;
  for (const auto& e : std::filesystem::recursive_directory_iterator(std::string(CLIC_SOURCE_DIR) + "/config")) {
    const std::string p = e.path().string();
    // The dataset configs (config/<dataset>/<setup>.yaml); the bases are loaded through them.
    if (e.path().extension() == ".yaml" && e.path().parent_path().filename() != "config") out.push_back(p);
  }
  std::sort(out.begin(), out.end());
  return out;
}

TEST(ShippedConfigs, EveryOneLoadsWithNoUnknownKey) {
  const auto configs = ShippedConfigs();
  ASSERT_GE(configs.size(), 8u);
  for (const std::string& path : configs) {
    SCOPED_TRACE(path);
    const Config cfg = Config::FromFile(path);
    const auto options = estimator::LoadEstimatorOptions(cfg);
    estimator::LoadSessionOptions(cfg, "/tmp");
    const auto setup = ros_shell::LoadSensorSetup(cfg);
    ros_shell::LoadNodeOptions(cfg, setup);
    EXPECT_EQ(cfg.UnusedKeys(), std::vector<std::string>{});
    EXPECT_EQ(options.lidars.size(), setup.lidar_topics.size());
    EXPECT_EQ(options.camera.has_value(), !setup.camera_topic.empty());
    EXPECT_EQ(options.camera.has_value(), path.find("/clic") != std::string::npos) << "clic*.yaml have a camera";
  }
}

TEST(ShippedConfigs, TheConfigurationDocIsUpToDate) {
  std::array<char, 4096> buffer;
  std::string generated;
  FILE* p = popen(CLIC_OPTIONS_DOC, "r");
  ASSERT_NE(p, nullptr);
  while (size_t n = fread(buffer.data(), 1, buffer.size(), p)) generated.append(buffer.data(), n);
  ASSERT_EQ(pclose(p), 0);
  std::ifstream in(std::string(CLIC_SOURCE_DIR) + "/docs/configuration.md");
  std::stringstream committed;
  committed << in.rdbuf();
  EXPECT_EQ(committed.str(), generated)
      << "docs/configuration.md is out of date: _build/devel/lib/clic/clic_options_doc > docs/configuration.md";
  // Every option of every section is documented, the ROS side's too.
  for (const char* key : {"`imu.topic`", "`imu.gyro_noise`", "`lidars.N.T_imu_lidar`", "`camera.T_imu_cam`",
                          "`tracker.max_gap_s`", "`visual.window_size`", "`health.seed_max_age_s`", "`output.map_voxel`",
                          "`ros.map_frame`", "`estimator.lidar_loss.type`", "`loop.async`"}) {
    EXPECT_NE(generated.find(key), std::string::npos) << key;
  }
}

}  // namespace
}  // namespace clic
