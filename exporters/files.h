// The output directory: atomic file writes and the record of every file written.
#pragma once
#include <cstdint>
#include <map>
#include <mutex>
#include <set>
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
std::string sha256_hex(const std::string& bytes);
std::string file_sha256_hex(const std::string& path);  // throws InputError if unreadable
std::string read_file_bytes(const std::string& path);  // throws InputError if unreadable

// Writes bytes to a temporary name in the same directory, then renames it into
// place: a reader never sees a half-written file under its final name.
void write_file_atomic(const std::string& path, std::span<const std::uint8_t> bytes);
void write_file_atomic(const std::string& path, const std::string& bytes);

class OutputDir {
 public:
  explicit OutputDir(std::string root);  // creates the directory

  // A build's directory, claimed before any work. Refuses (InputError) a path
  // through a file, a directory it cannot write into and one another build
  // holds; then creates it and holds an flock on root/.worldsmith.lock until
  // destroyed (the kernel drops it when the process dies). The first write
  // removes the previous manifest.json, so that an interrupted build leaves no
  // manifest describing files it replaced; every write is first recorded in
  // root/.worldsmith.journal, so that the next build knows them as ours.
  struct Build {};
  OutputDir(std::string root, Build);
  ~OutputDir();
  OutputDir(const OutputDir&) = delete;
  OutputDir& operator=(const OutputDir&) = delete;

  const std::string& root() const { return root_; }
  // Writes root/relative (making parent folders) and records it. Thread-safe.
  void write(const std::string& relative, std::span<const std::uint8_t> bytes);
  void write(const std::string& relative, const std::string& text);
  // Every file written so far, sorted by path.
  std::vector<WrittenFile> files() const;

  // A build's last step, after its manifest: removes the files earlier builds
  // wrote here that this one did not (only those whose bytes are still as
  // written), temporaries they left behind and the folders of ours left
  // empty; then the journal. Never anything else. Returns the paths removed.
  std::vector<std::string> remove_stale();
  // A build refused part way (bad input found by a stage): removes every file
  // it wrote and the folders of those left empty; in a directory no earlier
  // build wrote to, also the journal and the folders it made, so nothing is left.
  void discard();

 private:
  void begin_writing();  // with mutex_ held

  std::string root_;
  mutable std::mutex mutex_;
  std::vector<WrittenFile> files_;
  int lock_fd_ = -1, journal_fd_ = -1;  // a build's directory only
  bool writing_ = false;
  std::vector<std::string> made_;                         // the folders this build created, deepest first
  std::map<std::string, std::set<std::string>> earlier_;  // path -> sha256 of each version of ours
};

}  // namespace worldsmith::exporters
