#include "clic/common/log.h"

#include <cstdio>
#include <ostream>

namespace clic {

namespace log_detail {
void Put(std::ostream& os, const char* v) { os << v; }
void Put(std::ostream& os, std::string_view v) { os << v; }
void Put(std::ostream& os, const std::string& v) { os << v; }
void Put(std::ostream& os, char v) { os << v; }
void Put(std::ostream& os, bool v) { os << v; }
void Put(std::ostream& os, int v) { os << v; }
void Put(std::ostream& os, unsigned v) { os << v; }
void Put(std::ostream& os, long v) { os << v; }
void Put(std::ostream& os, unsigned long v) { os << v; }
void Put(std::ostream& os, long long v) { os << v; }
void Put(std::ostream& os, unsigned long long v) { os << v; }
void Put(std::ostream& os, float v) { os << v; }
void Put(std::ostream& os, double v) { os << v; }
}  // namespace log_detail

const char* LogLevelName(LogLevel level) {
  switch (level) {
    case LogLevel::kDebug: return "debug";
    case LogLevel::kInfo: return "info";
    case LogLevel::kWarn: return "warn";
    case LogLevel::kError: return "error";
  }
  return "?";
}

void StderrLogSink::Write(LogLevel level, std::string_view message) {
  std::fprintf(stderr, "[clic %s] %.*s\n", LogLevelName(level), static_cast<int>(message.size()),
               message.data());
}

Logger::Logger(std::shared_ptr<LogSink> sink, LogLevel min_level)
    : sink_(sink ? std::move(sink) : std::make_shared<StderrLogSink>()),
      once_(std::make_shared<OnceSet>()),
      min_level_(min_level) {}

void Logger::Log(LogLevel level, std::string_view message) const {
  if (Enabled(level)) sink_->Write(level, message);
}

bool Logger::LogOnce(LogLevel level, const std::string& key, std::string_view message) const {
  {
    std::lock_guard<std::mutex> lock(once_->mutex);
    if (!once_->keys.insert(key).second) return false;
  }
  Log(level, message);
  return true;
}

}  // namespace clic
