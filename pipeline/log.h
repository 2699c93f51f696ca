// Progress and messages on stderr: a bar with ETA on a terminal, plain lines
// otherwise, JSON lines with --log-format json; nothing with --quiet.
#pragma once
#include <chrono>
#include <mutex>
#include <string>

namespace worldsmith::pipeline {

enum class LogFormat { text, json };

class Log {
 public:
  Log(LogFormat format, bool quiet);
  void stage_begin(const std::string& stage);
  void progress(double fraction);  // of the current stage; thread-safe, throttled
  // With the process's peak resident memory so far where the system tells it
  // (Linux), in the log only: the stage that raises it holds the peak.
  void stage_end(double seconds);
  void info(const std::string& message);

 private:
  void emit_progress(double fraction, bool final);
  LogFormat format_;
  bool quiet_, tty_;
  std::mutex mutex_;
  std::string stage_;
  std::chrono::steady_clock::time_point start_, last_;
  int last_decile_ = -1;
};

}  // namespace worldsmith::pipeline
