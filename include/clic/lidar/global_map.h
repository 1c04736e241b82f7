#pragma once
/// The global map saved at the end of a run (and on request): every keyscan's world points in a
/// voxel grid (one point per voxel) with a size cap, written as a binary PCD file. With loop
/// closure it also keeps each keyscan in its own frame, so that it can be rebuilt at the
/// keyscans' corrected poses.
#include <Eigen/Geometry>
#include <cstdint>
#include <fstream>
#include <memory>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

namespace clic::lidar {

class GlobalMap {
 public:
  /// voxel: grid edge (m); max_points: the map stops growing there (the cap is reported once).
  /// keep_keyscans: AddKeyscan keeps each keyscan (downsampled to the voxel in its IMU frame) for
  /// Correct.
  GlobalMap(double voxel, size_t max_points, bool keep_keyscans = false);
  /// Adds world points; returns false once the cap is reached (points beyond it are dropped).
  bool Add(const std::vector<Eigen::Vector3d>& points_w);
  /// Adds a keyscan's world points, seen from the IMU pose T_w_i at t_ns (kept if keep_keyscans).
  bool AddKeyscan(int64_t t_ns, const Eigen::Isometry3d& T_w_i, const std::vector<Eigen::Vector3d>& points_w);
  /// Moves the kept keyscans to these poses (time, T_w_i; sorted by time; a keyscan whose time is
  /// not there keeps its pose) and rebuilds the grid from them. Returns how many moved.
  size_t Correct(const std::vector<std::pair<int64_t, Eigen::Isometry3d>>& poses);
  /// Keeps the memory bounded on long runs: every 50 keyscans, the points farther than `radius`
  /// from the newest one go to the file at `path` (deleted with the map) and leave memory. A place
  /// revisited after that may hold two points in a voxel. Not with keep_keyscans (Correct rebuilds
  /// the map from them).
  void SpillTo(const std::string& path, double radius);
  /// Writes every point, the spilled ones first, as a binary PCD; false if it cannot.
  bool Save(const std::string& path) const;
  size_t Size() const { return points_.size() + spilled_; }
  size_t Spilled() const { return spilled_; }
  size_t KeptKeyscans() const { return keyscans_.size(); }
  bool Full() const { return full_; }
  /// The points in memory (all of them unless spilled).
  const std::vector<Eigen::Vector3f>& Points() const { return points_; }

 private:
  double inv_voxel_;
  size_t max_points_;
  bool full_ = false;
  std::unordered_map<int64_t, uint32_t> index_;
  std::vector<Eigen::Vector3f> points_;
  struct Kept {
    int64_t t_ns;
    Eigen::Isometry3d T_w_i;
    std::vector<Eigen::Vector3f> points_i;  ///< one per voxel of the IMU frame
  };
  bool keep_;
  std::vector<Kept> keyscans_;
  void Spill(const Eigen::Vector3d& center);
  struct SpillFile {
    std::string path;
    std::ofstream out;
    ~SpillFile();
  };
  std::unique_ptr<SpillFile> spill_;
  double spill_radius_ = 0.0;
  size_t spilled_ = 0;
  int keyscans_since_spill_ = 0;
};

/// Writes x y z float32 points as a binary PCD (v0.7); returns false if the file cannot be written.
bool WritePcd(const std::string& path, const std::vector<Eigen::Vector3f>& points);
/// Reads a PCD written by WritePcd (binary x y z float32); returns false on another layout.
bool ReadPcd(const std::string& path, std::vector<Eigen::Vector3f>* points);

}  // namespace clic::lidar
