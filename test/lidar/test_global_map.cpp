#include "clic/lidar/global_map.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <random>
#include <unistd.h>

namespace clic::lidar {
namespace {

/// A box room 20 x 12 x 4 m (walls, floor and ceiling), sampled every 5 cm: the world.
std::vector<Eigen::Vector3d> Room() {
  std::vector<Eigen::Vector3d> pts;
  for (double a = 0.0; a <= 20.0; a += 0.05) {
    for (double b = 0.0; b <= 4.0; b += 0.05) {
      pts.emplace_back(a, 0.0, b);
      pts.emplace_back(a, 12.0, b);
    }
  }
  for (double a = 0.0; a <= 12.0; a += 0.05) {
    for (double b = 0.0; b <= 4.0; b += 0.05) {
      pts.emplace_back(0.0, a, b);
      pts.emplace_back(20.0, a, b);
    }
    for (double b = 0.0; b <= 20.0; b += 0.05) {
      pts.emplace_back(b, a, 0.0);
      pts.emplace_back(b, a, 4.0);
    }
  }
  return pts;
}

/// Distance from a point to the room's surfaces.
double OffTheRoom(const Eigen::Vector3f& p) {
  return std::min({std::abs(p.x()), std::abs(p.x() - 20.0f), std::abs(p.y()), std::abs(p.y() - 12.0f), std::abs(p.z()),
                   std::abs(p.z() - 4.0f)});
}

double MaxOffTheRoom(const GlobalMap& map) {
  double worst = 0.0;
  for (const Eigen::Vector3f& p : map.Points()) worst = std::max(worst, OffTheRoom(p));
  return worst;
}

/// The pose of keyscan k along a path through the room, and the same with a growing drift.
Eigen::Isometry3d TruePose(int k) {
  return Eigen::Translation3d(3.0 + 0.7 * k, 6.0 + std::sin(0.3 * k), 1.5) * Eigen::AngleAxisd(0.1 * k, Eigen::Vector3d::UnitZ());
}
Eigen::Isometry3d DriftedPose(int k) {
  const Eigen::Isometry3d drift =
      Eigen::Translation3d(0.02 * k, -0.015 * k, 0.01 * k) * Eigen::AngleAxisd(0.004 * k, Eigen::Vector3d::UnitZ());
  return drift * TruePose(k);
}

/// What a keyscan at the true pose holds: the room's points within 8 m, in the world frame of
/// the estimate (where the drifted pose puts them).
std::vector<Eigen::Vector3d> SeenFrom(const std::vector<Eigen::Vector3d>& room, int k) {
  const Eigen::Isometry3d T_true = TruePose(k), T_est = DriftedPose(k);
  std::vector<Eigen::Vector3d> out;
  for (const Eigen::Vector3d& p : room) {
    if ((p - T_true.translation()).norm() < 8.0) out.push_back(T_est * (T_true.inverse() * p));
  }
  return out;
}

TEST(GlobalMap, KeepsOnePointPerVoxelUpToItsCap) {
  GlobalMap map(0.2, 1000);
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 100; ++i) pts.emplace_back(0.01 * i, 0.0, 0.0);  // 1 m along x: 5 voxels
  EXPECT_TRUE(map.Add(pts));
  EXPECT_EQ(map.Size(), 5u);
  EXPECT_TRUE(map.Add(pts));  // the same voxels again
  EXPECT_EQ(map.Size(), 5u);
  std::vector<Eigen::Vector3d> many;
  for (int i = 0; i < 2000; ++i) many.emplace_back(0.5 * i, 10.0, 0.0);
  EXPECT_FALSE(map.Add(many));
  EXPECT_TRUE(map.Full());
  EXPECT_EQ(map.Size(), 1000u);
}

TEST(GlobalMap, RebuiltAtCorrectedPosesTheKeyscansLandOnTheWorld) {
  const std::vector<Eigen::Vector3d> room = Room();
  GlobalMap map(0.2, 5000000, true);
  GlobalMap plain(0.2, 5000000);  // what the map was without keeping keyscans
  constexpr int kScans = 20;
  for (int k = 0; k < kScans; ++k) {
    const auto pts = SeenFrom(room, k);
    ASSERT_TRUE(map.AddKeyscan(1000 + k, DriftedPose(k), pts));
    ASSERT_TRUE(plain.AddKeyscan(1000 + k, DriftedPose(k), pts));
  }
  EXPECT_EQ(map.KeptKeyscans(), static_cast<size_t>(kScans));
  EXPECT_EQ(plain.KeptKeyscans(), 0u);
  EXPECT_EQ(map.Size(), plain.Size());  // keeping changes nothing until a correction
  const double drifted = MaxOffTheRoom(map);
  EXPECT_GT(drifted, 0.3);  // the drift smears the room (0.4 m at the last keyscan)

  // A correction for the first half only (a loop's range); the others are in a later one.
  std::vector<std::pair<int64_t, Eigen::Isometry3d>> poses;
  for (int k = 0; k < kScans / 2; ++k) poses.emplace_back(1000 + k, TruePose(k));
  EXPECT_EQ(map.Correct(poses), static_cast<size_t>(kScans / 2));
  EXPECT_GT(MaxOffTheRoom(map), 0.3);  // the second half still drifted
  for (int k = kScans / 2; k < kScans; ++k) poses.emplace_back(1000 + k, TruePose(k));
  poses.emplace_back(5000, TruePose(0));  // a pose of no kept keyscan: ignored
  EXPECT_EQ(map.Correct(poses), static_cast<size_t>(kScans));
  // Every point is one the keyscan saw, at its true place (float precision aside).
  EXPECT_LT(MaxOffTheRoom(map), 1e-4);
  EXPECT_GT(map.Size(), plain.Size() / 3);  // the same room, one point per voxel of each keyscan

  // Written and read back.
  const std::string path =
      (std::filesystem::temp_directory_path() / ("clic_global_map_" + std::to_string(::getpid()) + ".pcd")).string();
  ASSERT_TRUE(WritePcd(path, map.Points()));
  std::vector<Eigen::Vector3f> back;
  ASSERT_TRUE(ReadPcd(path, &back));
  EXPECT_EQ(back.size(), map.Size());
  std::filesystem::remove(path);
}

TEST(GlobalMap, ALongRunSpillsFarPointsToDiskAndSavesThemAll) {
  const std::string dir = ::testing::TempDir() + "/spill_" + std::to_string(::getpid());
  std::filesystem::create_directories(dir);
  const std::string spill = dir + "/spill.bin", pcd = dir + "/map.pcd";
  std::vector<Eigen::Vector3d> all;
  {
    GlobalMap map(0.2, 10000000);
    map.SpillTo(spill, 100.0);
    // 200 keyscans along a 2 km straight road, a 10 x 10 m patch of points (1 m apart) at each.
    for (int k = 0; k < 200; ++k) {
      const Eigen::Vector3d at(10.0 * k, 0.0, 0.0);
      std::vector<Eigen::Vector3d> patch;
      for (int i = 0; i < 10; ++i) {
        for (int j = 0; j < 10; ++j) patch.push_back(at + Eigen::Vector3d(i, j - 5.0, 0.05));
      }
      all.insert(all.end(), patch.begin(), patch.end());
      map.AddKeyscan(k, Eigen::Isometry3d(Eigen::Translation3d(at)), patch);
    }
    EXPECT_EQ(map.Size(), all.size());
    EXPECT_GT(map.Spilled(), all.size() / 2);                // most of the road is on disk ...
    EXPECT_LT(map.Points().size(), 60u * 100u);              // ... memory holds the last 50 keyscans and 100 m
    ASSERT_TRUE(std::filesystem::exists(spill));
    ASSERT_TRUE(map.Save(pcd));
  }
  EXPECT_FALSE(std::filesystem::exists(spill));  // gone with the map
  std::vector<Eigen::Vector3f> saved;
  ASSERT_TRUE(ReadPcd(pcd, &saved));
  ASSERT_EQ(saved.size(), all.size());
  std::vector<std::array<float, 3>> a, b;
  for (const auto& p : all) a.push_back({static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())});
  for (const auto& p : saved) b.push_back({p.x(), p.y(), p.z()});
  std::sort(a.begin(), a.end());
  std::sort(b.begin(), b.end());
  EXPECT_EQ(a, b);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace clic::lidar
