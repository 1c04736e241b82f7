#include "clic/common/cli.h"

#include <cstdlib>
#include <sstream>

namespace clic {

void ArgParser::Option(const std::string& name, const std::string& help, std::optional<std::string> default_value,
                       bool required) {
  order_.push_back(name);
  specs_[name] = {Kind::kOption, help, std::move(default_value), required};
}

void ArgParser::Flag(const std::string& name, const std::string& help) {
  order_.push_back(name);
  specs_[name] = {Kind::kFlag, help, std::nullopt, false};
}

void ArgParser::Repeated(const std::string& name, const std::string& help) {
  order_.push_back(name);
  specs_[name] = {Kind::kRepeated, help, std::nullopt, false};
}

bool ArgParser::Parse(int argc, const char* const* argv, std::string* error) {
  for (int i = 1; i < argc; ++i) {
    std::string arg = argv[i];
    if (arg == "--help" || arg == "-h") {
      help_ = true;
      return true;
    }
    if (arg.rfind("--", 0) != 0) {
      *error = "unexpected argument '" + arg + "'";
      return false;
    }
    std::string name = arg.substr(2), value;
    bool inline_value = false;
    if (const size_t eq = name.find('='); eq != std::string::npos) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
      inline_value = true;
    }
    const auto it = specs_.find(name);
    if (it == specs_.end()) {
      *error = "unknown option --" + name;
      return false;
    }
    if (it->second.kind == Kind::kFlag) {
      flags_[name] = true;
      continue;
    }
    if (!inline_value) {
      if (i + 1 >= argc) {
        *error = "option --" + name + " needs a value";
        return false;
      }
      value = argv[++i];
    }
    if (it->second.kind == Kind::kRepeated) repeated_[name].push_back(value);
    else values_[name] = value;
  }
  for (const auto& [name, spec] : specs_) {
    if (spec.required && !values_.count(name)) {
      *error = "missing required option --" + name;
      return false;
    }
  }
  return true;
}

std::string ArgParser::Usage() const {
  std::ostringstream os;
  os << "usage: " << program_;
  for (const std::string& name : order_) {
    const Spec& s = specs_.at(name);
    if (s.required) os << " --" << name << " VALUE";
  }
  os << " [options]\n" << description_ << "\n\noptions:\n";
  for (const std::string& name : order_) {
    const Spec& s = specs_.at(name);
    os << "  --" << name << (s.kind == Kind::kFlag ? "" : " VALUE") << "\n      " << s.help;
    if (s.kind == Kind::kRepeated) os << " (repeatable)";
    if (s.default_value) os << " [default: " << *s.default_value << "]";
    if (s.required) os << " (required)";
    os << "\n";
  }
  return os.str();
}

std::string ArgParser::Get(const std::string& name) const {
  if (const auto it = values_.find(name); it != values_.end()) return it->second;
  const auto spec = specs_.find(name);
  return spec != specs_.end() && spec->second.default_value ? *spec->second.default_value : std::string();
}

bool ArgParser::Has(const std::string& name) const {
  const auto spec = specs_.find(name);
  return values_.count(name) || (spec != specs_.end() && spec->second.default_value.has_value());
}

bool ArgParser::FlagSet(const std::string& name) const { return flags_.count(name) > 0; }

const std::vector<std::string>& ArgParser::All(const std::string& name) const {
  static const std::vector<std::string> kEmpty;
  const auto it = repeated_.find(name);
  return it == repeated_.end() ? kEmpty : it->second;
}

bool ArgParser::GetDouble(const std::string& name, double* out, std::string* error) const {
  const std::string v = Get(name);
  char* end = nullptr;
  *out = std::strtod(v.c_str(), &end);
  if (v.empty() || *end != '\0') {
    *error = "--" + name + ": '" + v + "' is not a number";
    return false;
  }
  return true;
}

bool ArgParser::GetInt(const std::string& name, int64_t* out, std::string* error) const {
  const std::string v = Get(name);
  char* end = nullptr;
  *out = std::strtoll(v.c_str(), &end, 10);
  if (v.empty() || *end != '\0') {
    *error = "--" + name + ": '" + v + "' is not an integer";
    return false;
  }
  return true;
}

}  // namespace clic
