#pragma once
/// The core's one logging interface. The core never prints; it writes to a LogSink. The default sink
/// writes to stderr; the ROS shell installs one that forwards to rosconsole.
#include <memory>
#include <mutex>
#include <set>
#include <sstream>
#include <string>
#include <string_view>

namespace clic {

namespace log_detail {
// One argument of a log line into the stream. The common types go through these non-template
// functions (log.cpp): a log line's `os << a << b ...` chain would otherwise resolve operator<<
// against every overload the translation unit has seen (Eigen's, OpenCV's, PCL's) for each argument
// of each distinct call, most of the compile time of the estimator's files.
void Put(std::ostream& os, const char* v);
void Put(std::ostream& os, std::string_view v);
void Put(std::ostream& os, const std::string& v);
void Put(std::ostream& os, char v);
void Put(std::ostream& os, bool v);
void Put(std::ostream& os, int v);
void Put(std::ostream& os, unsigned v);
void Put(std::ostream& os, long v);
void Put(std::ostream& os, unsigned long v);
void Put(std::ostream& os, long long v);
void Put(std::ostream& os, unsigned long long v);
void Put(std::ostream& os, float v);
void Put(std::ostream& os, double v);
/// Any other type: its own operator<<.
template <typename T>
void Put(std::ostream& os, const T& v) {
  os << v;
}
}  // namespace log_detail

enum class LogLevel { kDebug = 0, kInfo = 1, kWarn = 2, kError = 3 };

/// Name of a level ("debug", "info", "warn", "error").
const char* LogLevelName(LogLevel level);

/// Destination of log lines.
class LogSink {
 public:
  virtual ~LogSink() = default;
  virtual void Write(LogLevel level, std::string_view message) = 0;
};

/// Writes "[clic level] message" lines to stderr.
class StderrLogSink : public LogSink {
 public:
  void Write(LogLevel level, std::string_view message) override;
};

/// A logger with a minimum level and once-per-key messages (for "logged once per cause").
/// Cheap to copy: copies share the sink and the once-set.
class Logger {
 public:
  /// Uses a StderrLogSink when sink is null.
  explicit Logger(std::shared_ptr<LogSink> sink = nullptr, LogLevel min_level = LogLevel::kInfo);

  void SetMinLevel(LogLevel level) { min_level_ = level; }
  LogLevel MinLevel() const { return min_level_; }
  bool Enabled(LogLevel level) const { return level >= min_level_; }

  void Log(LogLevel level, std::string_view message) const;
  /// Logs only the first time `key` is seen by this logger (and its copies); returns true if logged.
  bool LogOnce(LogLevel level, const std::string& key, std::string_view message) const;

  template <typename... Args>
  void Debug(const Args&... args) const { LogArgs(LogLevel::kDebug, args...); }
  template <typename... Args>
  void Info(const Args&... args) const { LogArgs(LogLevel::kInfo, args...); }
  template <typename... Args>
  void Warn(const Args&... args) const { LogArgs(LogLevel::kWarn, args...); }
  template <typename... Args>
  void Error(const Args&... args) const { LogArgs(LogLevel::kError, args...); }

 private:
  template <typename... Args>
  void LogArgs(LogLevel level, const Args&... args) const {
    if (!Enabled(level)) return;
    std::ostringstream os;
    (log_detail::Put(os, args), ...);
    Log(level, os.str());
  }

  struct OnceSet {
    std::mutex mutex;
    std::set<std::string> keys;
  };
  std::shared_ptr<LogSink> sink_;
  std::shared_ptr<OnceSet> once_;
  LogLevel min_level_;
};

}  // namespace clic
