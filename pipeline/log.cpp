#include "pipeline/log.h"

#include <sys/resource.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

namespace worldsmith::pipeline {

namespace {

// The process's peak resident memory so far in MiB (Linux gives kB), as
// time -v reports it at the end; nullopt where the system does not tell it.
std::optional<double> peak_memory_mib() {
  rusage u{};
  if (::getrusage(RUSAGE_SELF, &u) != 0 || u.ru_maxrss <= 0) return std::nullopt;
  return double(u.ru_maxrss) / 1024.0;
}

}  // namespace

Log::Log(LogFormat format, bool quiet) : format_(format), quiet_(quiet), tty_(::isatty(2) == 1) {}

void Log::stage_begin(const std::string& stage) {
  std::lock_guard lock(mutex_);
  stage_ = stage;
  start_ = last_ = std::chrono::steady_clock::now();
  last_decile_ = -1;
  if (quiet_) return;
  if (format_ == LogFormat::json)
    std::fprintf(stderr, "%s\n", nlohmann::json{{"event", "stage_begin"}, {"stage", stage}}.dump().c_str());
  else if (!tty_)
    std::fprintf(stderr, "%s: started\n", stage.c_str());
}

void Log::progress(double fraction) {
  if (quiet_) return;
  std::unique_lock lock(mutex_, std::try_to_lock);
  if (!lock.owns_lock()) return;  // another thread is reporting; skip rather than wait
  emit_progress(fraction, false);
}

void Log::emit_progress(double fraction, bool final) {
  const auto now = std::chrono::steady_clock::now();
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const int decile = int(std::floor(fraction * 10.0));
  if (format_ == LogFormat::text && tty_) {
    if (!final && now - last_ < std::chrono::milliseconds(100)) return;
    last_ = now;
    const int width = 30, filled = int(fraction * width);
    const double eta = fraction > 0.01 ? elapsed * (1.0 - fraction) / fraction : 0.0;
    std::fprintf(stderr, "\r%-10s [%s%s] %3d%%  ETA %5.1fs", stage_.c_str(),
                 std::string(std::size_t(filled), '#').c_str(), std::string(std::size_t(width - filled), '.').c_str(),
                 int(fraction * 100.0), eta);
    if (final) std::fprintf(stderr, "\n");
    return;
  }
  if (decile == last_decile_ || decile >= 10) return;
  last_decile_ = decile;
  if (format_ == LogFormat::json)
    std::fprintf(
        stderr, "%s\n",
        nlohmann::json{{"event", "progress"}, {"stage", stage_}, {"fraction", decile / 10.0}, {"elapsed_s", elapsed}}
            .dump()
            .c_str());
  else
    std::fprintf(stderr, "%s: %d%%\n", stage_.c_str(), decile * 10);
}

void Log::stage_end(double seconds) {
  std::lock_guard lock(mutex_);
  if (quiet_) return;
  const auto peak = peak_memory_mib();
  if (format_ == LogFormat::json) {
    nlohmann::json e{{"event", "stage_end"}, {"stage", stage_}, {"seconds", seconds}};
    if (peak) e["peak_memory_mib"] = std::round(*peak * 10) / 10;
    std::fprintf(stderr, "%s\n", e.dump().c_str());
    return;
  }
  if (tty_) emit_progress(1.0, true);
  const std::string memory = peak ? ", peak memory " + std::to_string(std::lround(*peak)) + " MiB" : "";
  std::fprintf(stderr, "%s: done in %.2f s%s\n", stage_.c_str(), seconds, memory.c_str());
}

void Log::info(const std::string& message) {
  std::lock_guard lock(mutex_);
  if (quiet_) return;
  if (format_ == LogFormat::json)
    std::fprintf(stderr, "%s\n", nlohmann::json{{"event", "info"}, {"message", message}}.dump().c_str());
  else
    std::fprintf(stderr, "%s\n", message.c_str());
}

}  // namespace worldsmith::pipeline
