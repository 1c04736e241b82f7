#pragma once
/// One declaration per option: every module declares its options once, as a list
///
///   #define CLIC_LOCAL_MAP_OPTIONS(X)   (each line but the last ends in a backslash)
///     X(opt, double, voxel, 1.0, "m", x > 0, "edge of a hash voxel")
///     X(opt, int, knn, 5, "", x >= 3, "plane fit: the k nearest map points")
///
/// of entries X(kind, type, name, default, unit, check, doc):
///   kind     opt (the default when the config has no value) or req (the config must give it)
///   type     double, int, int64_t, bool, std::string, clic::Doubles, Eigen::Vector3d,
///            Eigen::Isometry3d (a 4x4 transform in the config), or an options struct of its own
///            list (a subsection: its keys are name.*)
///   default  the value in code (parenthesize one with commas: (LossOptions{"huber", 3.0}))
///   unit     shown in the documentation ("" for none)
///   check    an expression in x, the value, that must hold ("true": anything); its text is the
///            documentation of the allowed values and the error message. Enumerations use
///            OneOf(x, "a", "b"): a wrong value is an error that lists the allowed ones.
///   doc      one sentence for the documentation
/// and makes its struct from it:
///
///   struct LocalMapOptions { CLIC_LOCAL_MAP_OPTIONS(CLIC_OPTION_MEMBER) CLIC_OPTION_VISITOR(CLIC_LOCAL_MAP_OPTIONS) };
///
/// From the same list come the loader (LoadOptions, options_loader.h), the effective config
/// (config_used.yaml, by the Config layer) and docs/configuration.md (clic_options_doc).
#include <Eigen/Geometry>

#include <initializer_list>
#include <string>
#include <vector>

namespace clic {

using Doubles = std::vector<double>;

/// Whether x is one of the listed values (an enumeration's check).
inline bool OneOf(const std::string& x, std::initializer_list<const char*> allowed) {
  for (const char* a : allowed) {
    if (x == a) return true;
  }
  return false;
}
template <typename... A>
bool OneOf(const std::string& x, const A&... allowed) {
  return OneOf(x, {allowed...});
}

/// What a visitor of an options struct is given for each option.
struct OptionInfo {
  const char* name;
  bool required;
  const char* unit;
  const char* check;  ///< the check's text
  const char* doc;
};

}  // namespace clic

/// A member with its default.
#define CLIC_OPTION_MEMBER(kind, type, name, def, unit, check, doc) type name = def;

#define CLIC_OPTION_KIND_opt false
#define CLIC_OPTION_KIND_req true

/// v(info, member, check) for each option: check(x) is the option's check.
#define CLIC_OPTION_VISIT(kind, type, name, def, unit, check, doc)                          \
  v(::clic::OptionInfo{#name, CLIC_OPTION_KIND_##kind, unit, #check, doc}, name,            \
    [](const type& x) -> bool { (void)x; return check; });

/// The struct's Visit(v) (const and not), from its option list.
#define CLIC_OPTION_VISITOR(LIST)                 \
  template <class Visitor>                        \
  void Visit(Visitor&& v) {                       \
    LIST(CLIC_OPTION_VISIT)                       \
  }                                               \
  template <class Visitor>                        \
  void Visit(Visitor&& v) const {                 \
    LIST(CLIC_OPTION_VISIT)                       \
  }
