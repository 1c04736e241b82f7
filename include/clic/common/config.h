#pragma once
/// The YAML configuration layer. Modules read their options by dotted key
/// ("estimator.eta", "lidars.1.T_imu_lidar"; a number in the path indexes a sequence).
/// The layer records which keys were read, so that keys nobody read (typos) can be warned about;
/// applies command-line / ROS-param overrides ("estimator.eta=6"); and produces the effective
/// configuration (file values, overrides and the defaults actually used) as YAML, to be printed
/// once and saved beside the results as config_used.yaml.
///
/// Supported option types T for Get/Require:
///   bool                      true / false (also True/TRUE/False/FALSE); not yes/no/on/off/1/0
///   int, int64_t              decimal integers ("-3", "+7"); "3.0" and out-of-range values are errors
///   double                    any decimal or exponent form ("6", "0.5", "1e-3"), .inf, -.inf, .nan
///   std::string               any scalar, as written ("/points", "6")
///   std::vector<double>, std::vector<int>, std::vector<std::string>   a sequence of such scalars
///   Eigen::Vector3d           a sequence of 3 numbers
///   Eigen::Matrix4d           a 4x4 transform: 16 numbers in row-major order, either flat
///                             [r00, r01, r02, t0, r10, ..., 0, 0, 0, 1] or as 4 rows of 4
///                             (Kalibr style); the last row must be [0, 0, 0, 1] (within 1e-6)
/// A present value of the wrong type (or null, e.g. "key:" with nothing after it) throws
/// ConfigError naming the key, the expected type, the file and the line; it never falls back to
/// the default.
///
/// Example:
///   Config cfg = Config::FromFile(path);
///   cfg.ApplyOverrides(args.All("set"));           // before any Get
///   const double eta = cfg.Get("estimator.eta", 6.0);
///   for (size_t i = 0; i < cfg.Size("lidars"); ++i)
///     topics.push_back(cfg.Require<std::string>("lidars." + std::to_string(i) + ".topic"));
///   cfg.WarnUnused(log);
///   log.Info("effective config:\n", cfg.EffectiveYaml());
///   cfg.SaveEffective(out_dir + "/config_used.yaml");
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include <Eigen/Core>

#include "clic/common/log.h"

namespace clic {

/// A configuration error (missing required key, wrong type, bad override, unreadable file): the
/// message names the key and the file.
class ConfigError : public std::runtime_error {
 public:
  using runtime_error::runtime_error;
};

namespace config_detail {
template <typename T, typename... Ts>
inline constexpr bool kOneOf = (std::is_same_v<T, Ts> || ...);
template <typename T>
inline constexpr bool kSupported =
    kOneOf<T, bool, int, int64_t, double, std::string, std::vector<double>, std::vector<int>,
           std::vector<std::string>, Eigen::Vector3d, Eigen::Matrix4d>;
}  // namespace config_detail

/// A parsed configuration with usage bookkeeping. Cheap to copy: copies share the document and the
/// bookkeeping (like Logger), so reads through any copy count for UnusedKeys()/EffectiveYaml(), and
/// ApplyOverrides() on a copy changes them all. Not thread-safe.
class Config {
 public:
  /// Loads a YAML file (throws ConfigError with the file name and yaml-cpp's line/column on a parse
  /// error or a missing file). The top level must be a map (an empty file is an empty config);
  /// duplicate keys and keys containing '.' are errors. A top-level `base: FILE` (relative to this
  /// file; it may have a base of its own) gives the keys this file does not set: maps are merged
  /// key by key, anything else (a value, a sequence such as `lidars`) is this file's.
  static Config FromFile(const std::string& path);
  /// Parses YAML text; `name` stands for the file in messages.
  static Config FromString(const std::string& yaml, const std::string& name = "<string>");

  /// Applies "dotted.key=value" overrides in order (value parsed as YAML: "3", "true", "[1, 2]",
  /// "/topic"; an empty value is the empty string). Sequence indices are numbers in the path
  /// ("lidars.1.topic"); index == size appends. Creates missing keys (an override of a key nobody
  /// reads is then reported as unused like any other). Throws ConfigError on a malformed override
  /// (no '=', empty key, unparsable value, index past the end, a path through a scalar).
  /// Call before any Get.
  void ApplyOverrides(const std::vector<std::string>& overrides);

  /// Reads an option; records it as used and writes the value used (the default if absent) into
  /// the effective config. Throws ConfigError if present with the wrong type.
  template <typename T>
  T Get(const std::string& key, const T& default_value) const {
    static_assert(config_detail::kSupported<T>, "Config::Get: unsupported option type (see config.h)");
    return Read<T>(key, &default_value);
  }
  /// Get<std::string> for a string-literal default: cfg.Get("lidars.0.topic", "/points").
  std::string Get(const std::string& key, const char* default_value) const {
    return Get<std::string>(key, std::string(default_value));
  }
  /// Reads a required option; throws ConfigError "missing required key 'a.b' in FILE" if absent.
  template <typename T>
  T Require(const std::string& key) const {
    static_assert(config_detail::kSupported<T>, "Config::Require: unsupported option type (see config.h)");
    return Read<T>(key, nullptr);
  }
  /// Whether the key is present (a null value counts as present). Marks the key as used.
  bool Has(const std::string& key) const;
  /// Number of elements of a sequence at key (0 if absent; ConfigError if present but not a
  /// sequence). Marks the key as used. For per-LiDAR lists: Get<std::string>("lidars.0.topic").
  size_t Size(const std::string& key) const;

  /// Keys present in the file/overrides that no Get/Require/Has/Size touched (full dotted paths,
  /// leaves only), sorted. A leaf is a scalar, a null, an empty map, or a sequence without maps in
  /// it (a whole list or transform is one leaf); sequences of maps are entered ("lidars.0.topik").
  std::vector<std::string> UnusedKeys() const;
  /// Logs one warning per unused key (once per key per logger):
  /// "config FILE: unknown key 'x.y' (ignored) -- a typo?", plus " Did you mean 'x.z'?" when a key
  /// that was read but absent is within two edits.
  void WarnUnused(const Logger& log) const;
  /// The effective configuration as YAML text: every value read (file or override value as
  /// written, or the default used), in the file's key order with defaults after the file's keys of
  /// the same map; lists in flow style. Unused keys are listed in a trailing comment.
  /// Parsing it back with FromString gives the same values for the same Gets.
  std::string EffectiveYaml() const;
  /// Writes EffectiveYaml() to path (e.g. "<results>/config_used.yaml"); ConfigError on failure.
  void SaveEffective(const std::string& path) const;
  /// The file name (or the name given to FromString).
  const std::string& Source() const;

 private:
  struct State;
  explicit Config(std::shared_ptr<State> state);
  /// Reads key as T; default_value == nullptr makes the key required. Instantiated for the
  /// supported types in config.cpp.
  template <typename T>
  T Read(const std::string& key, const T* default_value) const;

  std::shared_ptr<State> state_;
};

}  // namespace clic
