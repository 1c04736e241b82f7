#include "clic/common/log.h"

#include <cstdio>

namespace clic {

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
