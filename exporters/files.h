// The output directory: atomic file writes and the record of every file written.
#pragma once
#include <cstdint>
#include <mutex>
#include <span>
#include <string>
#include <vector>

namespace worldsmith::exporters {

struct WrittenFile {
  std::string path;  // relative to the output directory, '/' separated
  std::uint64_t bytes = 0;
  std::string sha256;
};

std::string sha256_hex(std::span<const std::uint8_t> bytes);
std::string file_sha256_hex(const std::string& path);  // throws InputError if unreadable
std::string read_file_bytes(const std::string& path);  // throws InputError if unreadable

// Writes bytes to a temporary name in the same directory, then renames it into
// place: a reader never sees a half-written file under its final name.
void write_file_atomic(const std::string& path, std::span<const std::uint8_t> bytes);

class OutputDir {
 public:
  explicit OutputDir(std::string root);  // creates the directory
  const std::string& root() const { return root_; }
  // Writes root/relative (making parent folders) and records it. Thread-safe.
  void write(const std::string& relative, std::span<const std::uint8_t> bytes);
  void write(const std::string& relative, const std::string& text);
  // Every file written so far, sorted by path.
  std::vector<WrittenFile> files() const;

 private:
  std::string root_;
  mutable std::mutex mutex_;
  std::vector<WrittenFile> files_;
};

}  // namespace worldsmith::exporters
