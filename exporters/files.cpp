#include "exporters/files.h"

#include <fcntl.h>
#include <openssl/evp.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "mesh/error.h"

namespace worldsmith::exporters {

namespace {
namespace fs = std::filesystem;

constexpr const char* kLock = ".worldsmith.lock";
constexpr const char* kJournal = ".worldsmith.journal";

std::string hex(const unsigned char* d, unsigned n) {
  static const char* digits = "0123456789abcdef";
  std::string s;
  for (unsigned i = 0; i < n; ++i) s += digits[d[i] >> 4], s += digits[d[i] & 15];
  return s;
}

std::string why(int err) { return err == EACCES || err == EPERM ? "permission denied" : std::strerror(err); }

std::vector<std::string> parts_of(const std::string& relative) {
  std::vector<std::string> parts;
  std::stringstream s(relative);
  for (std::string part; std::getline(s, part, '/');) parts.push_back(part);
  return parts;
}

// A path a record (manifest or journal) may name: strictly below the root, and
// not the directory's own bookkeeping. Records are files anyone can edit.
bool recordable(const std::string& relative) {
  if (relative.empty() || relative.front() == '/' || relative.back() == '/' ||
      relative.find('\0') != std::string::npos || relative.find('\n') != std::string::npos || relative == kLock ||
      relative == kJournal)
    return false;
  for (const auto& part : parts_of(relative))
    if (part.empty() || part == "." || part == "..") return false;
  return true;
}

// root/relative is a regular file (or a folder) reached through real folders:
// a symbolic link on the way may lead out of the directory, so nothing past it is ours.
bool plain_below(const fs::path& root, const std::string& relative, fs::file_type type = fs::file_type::regular) {
  const auto parts = parts_of(relative);
  fs::path p = root;
  for (std::size_t k = 0; k < parts.size(); ++k) {
    p /= parts[k];
    std::error_code ec;
    if (fs::symlink_status(p, ec).type() != (k + 1 < parts.size() ? fs::file_type::directory : type)) return false;
  }
  return true;
}

// Every version of every file the earlier builds wrote here, by path: the
// previous manifest's files and the journal an interrupted build left.
std::map<std::string, std::set<std::string>> read_records(const fs::path& root) {
  std::map<std::string, std::set<std::string>> records;
  std::error_code ec;
  if (fs::is_regular_file(root / "manifest.json", ec)) try {
      const auto m = nlohmann::json::parse(read_file_bytes((root / "manifest.json").string()));
      for (const auto& f : m.at("files")) {
        const auto path = f.at("path").get<std::string>();
        if (recordable(path)) records[path].insert(f.at("sha256").get<std::string>());
      }
    } catch (const std::exception&) {  // not a manifest of ours: nothing to go by
    }
  std::ifstream journal(root / kJournal);
  for (std::string line; std::getline(journal, line);)
    if (line.size() > 65 && line[64] == ' ' && recordable(line.substr(65)))
      records[line.substr(65)].insert(line.substr(0, 64));
  return records;
}

// Who holds the lock, from the line it writes there once it has it.
std::string holder(int fd) {
  for (int tries = 0; tries < 50; ++tries) {
    char text[32] = {};
    const ssize_t n = ::pread(fd, text, sizeof text - 1, 0);
    if (n > 1 && text[n - 1] == '\n') return "pid " + std::string(text, std::size_t(n - 1));
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return "pid unknown";
}

// An exclusive flock on root/.worldsmith.lock, not waited for. The file
// stays whatever happens to its holder; a holder that ends removes it, so a
// lock taken on a file since removed is taken again on the new one.
int claim_lock(const std::string& root) {
  const std::string path = root + "/" + kLock;
  for (;;) {
    const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) throw InputError(root + ": " + why(errno) + " (cannot create files in the output directory)");
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int err = errno;
      const std::string message = err == EWOULDBLOCK ? root + ": another worldsmith build (" + holder(fd) +
                                                           ") is writing into this directory (it holds " + path +
                                                           "); wait for it to end or build into another directory"
                                                     : path + ": cannot lock (" + std::strerror(err) + ")";
      ::close(fd);
      if (err == EWOULDBLOCK) throw InputError(message);
      throw std::runtime_error(message);
    }
    struct stat held, named;
    if (::fstat(fd, &held) == 0 && ::stat(path.c_str(), &named) == 0 && held.st_dev == named.st_dev &&
        held.st_ino == named.st_ino) {
      const std::string pid = std::to_string(::getpid()) + "\n";
      if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, pid.data(), pid.size(), 0) != ssize_t(pid.size()))
        throw std::runtime_error(path + ": cannot write (" + std::strerror(errno) + ")");
      return fd;
    }
    ::close(fd);
  }
}

std::span<const std::uint8_t> bytes_of(const std::string& s) {
  return std::span(reinterpret_cast<const std::uint8_t*>(s.data()), s.size());
}

}  // namespace

std::string sha256_hex(const std::string& bytes) { return sha256_hex(bytes_of(bytes)); }

void write_file_atomic(const std::string& path, const std::string& bytes) { write_file_atomic(path, bytes_of(bytes)); }

std::string sha256_hex(std::span<const std::uint8_t> bytes) {
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned n = 0;
  EVP_Digest(bytes.data(), bytes.size(), md, &n, EVP_sha256(), nullptr);
  return hex(md, n);
}

std::string file_sha256_hex(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open for reading");
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), {});
  return sha256_hex(bytes);
}

void write_file_atomic(const std::string& path, std::span<const std::uint8_t> bytes) {
  const std::string tmp = path + ".tmp-" + std::to_string(::getpid());
  FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) throw std::runtime_error(path + ": cannot write (" + std::strerror(errno) + ")");
  bool ok = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
  ok = (std::fflush(f) == 0) && ok;
  ok = (::fsync(::fileno(f)) == 0) && ok;
  ok = (std::fclose(f) == 0) && ok;
  if (!ok || std::rename(tmp.c_str(), path.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(tmp.c_str());
    throw std::runtime_error(path + ": cannot write (" + why + ")");
  }
}

OutputDir::OutputDir(std::string root) : root_(std::move(root)) {
  std::error_code ec;
  std::filesystem::create_directories(root_, ec);
  if (ec || !std::filesystem::is_directory(root_))
    throw std::runtime_error(root_ + ": cannot create the output directory (" + ec.message() + ")");
}

OutputDir::OutputDir(std::string root, Build) : root_(std::move(root)) {
  // The nearest part of the path that exists decides: a folder we may write into.
  fs::path existing = root_;
  std::error_code ec;
  fs::file_status st = fs::status(existing, ec);
  while (st.type() == fs::file_type::not_found) {
    fs::path up = existing.parent_path();
    if (up.empty()) up = ".";
    if (up == existing) break;
    existing = up;
    st = fs::status(existing, ec);
  }
  const bool itself = existing == fs::path(root_);
  if (st.type() == fs::file_type::none || st.type() == fs::file_type::not_found)
    throw InputError(existing.string() + ": " + why(ec.value()) +
                     (itself ? "" : " (on the way to the output directory " + root_ + ")"));
  if (!fs::is_directory(st))
    throw InputError(itself ? root_ + ": exists and is not a directory"
                            : existing.string() + ": not a directory, so the output directory " + root_ +
                                  " cannot be made in it");
  if (::access(existing.c_str(), W_OK | X_OK) != 0)
    throw InputError(existing.string() + ": " + why(errno) +
                     (itself ? " (cannot write into the output directory)"
                             : " (cannot make the output directory " + root_ + " in it)"));
  for (fs::path p = root_; p != existing && !p.empty(); p = p.parent_path())
    made_.push_back(p.string());  // deepest first
  fs::create_directories(root_, ec);
  if (ec) throw InputError(root_ + ": cannot create the output directory (" + ec.message() + ")");
  lock_fd_ = claim_lock(root_);  // also the probe: a file of ours made in it
  earlier_ = read_records(root_);
}

OutputDir::~OutputDir() {
  if (journal_fd_ >= 0) ::close(journal_fd_);
  if (lock_fd_ >= 0) {
    ::unlink((root_ + "/" + kLock).c_str());  // before closing, while still ours
    ::close(lock_fd_);
  }
  // Refused before the first write: leave no trace of the folders we made.
  if (!writing_)
    for (const auto& d : made_) {
      std::error_code ec;
      fs::remove(d, ec);  // only while empty
    }
}

void OutputDir::begin_writing() {
  // The journal first, with every earlier file: killed after the manifest has
  // gone, the next build still knows them.
  std::string text;
  for (const auto& [path, hashes] : earlier_)
    for (const auto& sha : hashes) text += sha + " " + path + "\n";
  const std::string journal = root_ + "/" + kJournal;
  write_file_atomic(journal, text);
  journal_fd_ = ::open(journal.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (journal_fd_ < 0) throw std::runtime_error(journal + ": cannot open (" + std::strerror(errno) + ")");
  const std::string manifest = root_ + "/manifest.json";
  if (std::remove(manifest.c_str()) != 0 && errno != ENOENT)
    throw std::runtime_error(manifest + ": cannot remove (" + std::strerror(errno) + ")");
  writing_ = true;
}

void OutputDir::write(const std::string& relative, std::span<const std::uint8_t> bytes) {
  const fs::path full = fs::path(root_) / relative;
  WrittenFile w{relative, bytes.size(), sha256_hex(bytes)};
  if (lock_fd_ >= 0) {  // recorded before the file exists, even as a temporary
    std::lock_guard lock(mutex_);
    if (!writing_) begin_writing();
    const std::string line = w.sha256 + " " + relative + "\n";
    if (::write(journal_fd_, line.data(), line.size()) != ssize_t(line.size()))
      throw std::runtime_error(root_ + "/" + kJournal + ": cannot write (" + std::strerror(errno) + ")");
  }
  std::error_code ec;
  fs::create_directories(full.parent_path(), ec);
  if (ec) throw std::runtime_error(full.parent_path().string() + ": cannot create the folder (" + ec.message() + ")");
  write_file_atomic(full.string(), bytes);
  std::lock_guard lock(mutex_);
  auto it = std::find_if(files_.begin(), files_.end(), [&](const WrittenFile& f) { return f.path == relative; });
  if (it != files_.end())
    *it = w;
  else
    files_.push_back(w);
}

void OutputDir::write(const std::string& relative, const std::string& text) { write(relative, bytes_of(text)); }

std::vector<WrittenFile> OutputDir::files() const {
  std::lock_guard lock(mutex_);
  std::vector<WrittenFile> v = files_;
  std::sort(v.begin(), v.end(), [](const WrittenFile& a, const WrittenFile& b) { return a.path < b.path; });
  return v;
}

std::vector<std::string> OutputDir::remove_stale() {
  std::lock_guard lock(mutex_);
  const fs::path root(root_);
  std::set<std::string> current;
  for (const auto& f : files_) current.insert(f.path);
  std::vector<std::string> removed;
  std::set<std::string> folders;  // of ours, relative; "" is the root
  auto folder_of = [](const std::string& path) { return fs::path(path).parent_path().string(); };
  std::error_code ec;
  for (const auto& [path, hashes] : earlier_) {
    if (current.count(path) || !plain_below(root, path)) continue;
    std::string sha;
    try {
      sha = file_sha256_hex((root / path).string());
    } catch (const InputError&) {
      continue;
    }
    if (!hashes.count(sha)) continue;  // changed since it was written: not ours any more
    if (fs::remove(root / path, ec)) removed.push_back(path), folders.insert(folder_of(path));
  }

  // Temporaries of killed builds beside names of ours: <name>.tmp-<pid>.
  std::map<std::string, std::set<std::string>> names;  // folder -> names of ours in it
  for (const auto& [path, hashes] : earlier_) names[folder_of(path)].insert(fs::path(path).filename().string());
  for (const auto& path : current) names[folder_of(path)].insert(fs::path(path).filename().string());
  const std::string mine = std::to_string(::getpid());
  for (const auto& [folder, ours] : names) {
    if (!folder.empty() && !plain_below(root, folder, fs::file_type::directory)) continue;
    std::vector<fs::path> leftovers;
    for (const auto& e : fs::directory_iterator(root / folder, ec)) {
      const std::string n = e.path().filename().string();
      const auto at = n.rfind(".tmp-");
      if (at == std::string::npos || at == 0 || !ours.count(n.substr(0, at))) continue;
      const std::string pid = n.substr(at + 5);
      if (pid.empty() || pid == mine ||
          !std::all_of(pid.begin(), pid.end(), [](char c) { return c >= '0' && c <= '9'; }))
        continue;
      if (e.symlink_status(ec).type() == fs::file_type::regular) leftovers.push_back(e.path());
    }
    for (const auto& p : leftovers)
      if (fs::remove(p, ec))
        removed.push_back(folder.empty() ? p.filename().string() : folder + "/" + p.filename().string()),
            folders.insert(folder);
  }

  // Folders of ours left empty, deepest first; rmdir leaves any that are not.
  for (auto it = folders.rbegin(); it != folders.rend(); ++it)
    for (fs::path f = *it; !f.empty(); f = f.parent_path())
      if (::rmdir((root / f).c_str()) != 0) break;

  if (journal_fd_ >= 0) ::close(journal_fd_), journal_fd_ = -1;
  ::unlink((root_ + "/" + kJournal).c_str());
  earlier_.clear();
  return removed;
}

void OutputDir::discard() {
  std::lock_guard lock(mutex_);
  const fs::path root(root_);
  std::set<std::string> folders;
  std::error_code ec;
  for (const auto& f : files_)
    if (fs::remove(root / f.path, ec)) folders.insert(fs::path(f.path).parent_path().string());
  files_.clear();
  for (auto it = folders.rbegin(); it != folders.rend(); ++it)
    for (fs::path f = *it; !f.empty(); f = f.parent_path())
      if (::rmdir((root / f).c_str()) != 0) break;
  // With no earlier build's files left to clean up, the journal goes too, and the folders this build made.
  if (earlier_.empty()) {
    if (journal_fd_ >= 0) ::close(journal_fd_), journal_fd_ = -1;
    ::unlink((root_ + "/" + kJournal).c_str());
    writing_ = false;
  }
}

std::string read_file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open for reading");
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

}  // namespace worldsmith::exporters
