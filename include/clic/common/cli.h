#pragma once
/// A small command-line parser for the tools: --name value options, --flag switches and
/// repeatable options, with a generated usage text. Unknown options and missing values are errors.
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace clic {

class ArgParser {
 public:
  explicit ArgParser(std::string program, std::string description)
      : program_(std::move(program)), description_(std::move(description)) {}

  /// An option taking a value; required options have no default.
  void Option(const std::string& name, const std::string& help, std::optional<std::string> default_value = {},
              bool required = false);
  /// A switch without a value.
  void Flag(const std::string& name, const std::string& help);
  /// An option that may be given several times.
  void Repeated(const std::string& name, const std::string& help);

  /// Parses argv; on failure returns false and sets *error (the usage is in Usage()).
  /// "--help" sets HelpRequested().
  bool Parse(int argc, const char* const* argv, std::string* error);
  bool HelpRequested() const { return help_; }
  std::string Usage() const;

  std::string Get(const std::string& name) const;
  bool Has(const std::string& name) const;
  bool FlagSet(const std::string& name) const;
  const std::vector<std::string>& All(const std::string& name) const;
  /// Numeric accessors; set *error and return false on a malformed number.
  bool GetDouble(const std::string& name, double* out, std::string* error) const;
  bool GetInt(const std::string& name, int64_t* out, std::string* error) const;

 private:
  enum class Kind { kOption, kFlag, kRepeated };
  struct Spec {
    Kind kind;
    std::string help;
    std::optional<std::string> default_value;
    bool required = false;
  };
  std::string program_, description_;
  std::vector<std::string> order_;
  std::map<std::string, Spec> specs_;
  std::map<std::string, std::string> values_;
  std::map<std::string, std::vector<std::string>> repeated_;
  std::map<std::string, bool> flags_;
  bool help_ = false;
};

}  // namespace clic
