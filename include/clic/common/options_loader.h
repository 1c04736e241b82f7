#pragma once
/// Loading, checking and documenting an options struct declared with option_table.h.
///
///   LoadOptions(cfg, "map", &options.map);            // map.voxel, map.knn, ...
///   DescribeOptions<lidar::LocalMapOptions>("map", &rows);  // for docs/configuration.md
///
/// A present value is read with Config::Get (so it is recorded for config_used.yaml and for the
/// unknown-key check), an absent one keeps the default, a required absent one is an error, and a
/// value whose check fails is an error naming the key, the value, what is allowed and the file.
#include <iomanip>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "clic/common/config.h"
#include "clic/common/option_table.h"

namespace clic {
namespace options_detail {

/// A struct with Visit(v) of its own: a subsection (detected through a generic visitor).
struct Probe {
  template <typename I, typename M, typename C>
  void operator()(I, M&, C) const {}
};
template <typename T, typename = void>
struct HasVisit : std::false_type {};
template <typename T>
struct HasVisit<T, std::void_t<decltype(std::declval<T&>().Visit(Probe{}))>> : std::true_type {};

/// The YAML form of a value (for messages and the documentation).
template <typename T>
std::string Show(const T& x) {
  std::ostringstream s;
  if constexpr (std::is_same_v<T, bool>) {
    s << (x ? "true" : "false");
  } else if constexpr (std::is_same_v<T, std::string>) {
    s << (x.empty() ? "\"\"" : x);
  } else if constexpr (std::is_same_v<T, Doubles>) {
    s << "[";
    for (size_t i = 0; i < x.size(); ++i) s << (i ? ", " : "") << x[i];
    s << "]";
  } else if constexpr (std::is_same_v<T, Eigen::Vector3d>) {
    s << "[" << x.x() << ", " << x.y() << ", " << x.z() << "]";
  } else if constexpr (std::is_same_v<T, Eigen::Isometry3d>) {
    s << (x.isApprox(Eigen::Isometry3d::Identity()) ? "identity" : "a 4x4 transform");
  } else {
    s << x;
  }
  return s.str();
}

template <typename T>
const char* TypeName() {
  if constexpr (std::is_same_v<T, bool>) return "bool";
  else if constexpr (std::is_same_v<T, int> || std::is_same_v<T, int64_t>) return "int";
  else if constexpr (std::is_same_v<T, double>) return "float";
  else if constexpr (std::is_same_v<T, std::string>) return "string";
  else if constexpr (std::is_same_v<T, Doubles>) return "list of floats";
  else if constexpr (std::is_same_v<T, Eigen::Vector3d>) return "3 floats";
  else if constexpr (std::is_same_v<T, Eigen::Isometry3d>) return "4x4 transform (row-major)";
  else return "section";
}

/// A check's text as the documentation and the messages say it: "x > 0" -> "> 0",
/// OneOf(x, "a", "b") -> "one of: a, b", !x.empty() -> "not empty", && -> "and".
std::string Readable(const std::string& check);

/// A 4x4 transform of the config as an isometry; its rotation must be orthonormal (1e-3).
Eigen::Isometry3d ToIsometry(const Eigen::Matrix4d& m, const std::string& key, const std::string& source);

}  // namespace options_detail

/// Reads every option of s from the section `prefix` ("map": map.voxel, ...) of the config.
template <typename S>
void LoadOptions(const Config& c, const std::string& prefix, S* s) {
  s->Visit([&](const OptionInfo& info, auto& member, auto check) {
    using T = std::decay_t<decltype(member)>;
    const std::string key = prefix.empty() ? info.name : prefix + "." + info.name;
    if constexpr (options_detail::HasVisit<T>::value) {
      LoadOptions(c, key, &member);
    } else {
      if constexpr (std::is_same_v<T, Eigen::Isometry3d>) {
        const Eigen::Matrix4d m = info.required ? c.Require<Eigen::Matrix4d>(key) : c.Get<Eigen::Matrix4d>(key, member.matrix());
        member = options_detail::ToIsometry(m, key, c.Source());
      } else {
        member = info.required ? c.Require<T>(key) : c.Get<T>(key, member);
      }
      if (!check(member)) {
        throw ConfigError("config " + c.Source() + ": " + key + " = " + options_detail::Show(member) +
                          " is not allowed: it must be " + options_detail::Readable(info.check));
      }
    }
  });
}

/// One row of the documentation.
struct OptionRow {
  std::string key, type, default_value, unit, allowed, doc;
  bool required = false;
};

/// The documentation rows of every option of S under `prefix`, with S's defaults.
template <typename S>
void DescribeOptions(const std::string& prefix, std::vector<OptionRow>* rows, const S& defaults = S()) {
  defaults.Visit([&](const OptionInfo& info, const auto& member, auto) {
    using T = std::decay_t<decltype(member)>;
    const std::string key = prefix.empty() ? info.name : prefix + "." + info.name;
    if constexpr (options_detail::HasVisit<T>::value) {
      DescribeOptions(key, rows, member);
    } else {
      OptionRow r;
      r.key = key;
      r.type = options_detail::TypeName<T>();
      r.default_value = info.required ? "(required)" : options_detail::Show(member);
      r.unit = info.unit;
      r.allowed = std::string(info.check) == "true" ? "" : options_detail::Readable(info.check);
      r.doc = info.doc;
      r.required = info.required;
      rows->push_back(std::move(r));
    }
  });
}

}  // namespace clic
