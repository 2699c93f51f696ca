#include "exporters/files.h"

#include <openssl/evp.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "mesh/error.h"

namespace worldsmith::exporters {

namespace {
std::string hex(const unsigned char* d, unsigned n) {
  static const char* digits = "0123456789abcdef";
  std::string s;
  for (unsigned i = 0; i < n; ++i) s += digits[d[i] >> 4], s += digits[d[i] & 15];
  return s;
}
}  // namespace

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

void OutputDir::write(const std::string& relative, std::span<const std::uint8_t> bytes) {
  const std::filesystem::path full = std::filesystem::path(root_) / relative;
  std::error_code ec;
  std::filesystem::create_directories(full.parent_path(), ec);
  write_file_atomic(full.string(), bytes);
  WrittenFile w{relative, bytes.size(), sha256_hex(bytes)};
  std::lock_guard lock(mutex_);
  auto it = std::find_if(files_.begin(), files_.end(), [&](const WrittenFile& f) { return f.path == relative; });
  if (it != files_.end()) *it = w;
  else files_.push_back(w);
}

void OutputDir::write(const std::string& relative, const std::string& text) {
  write(relative, std::span(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()));
}

std::vector<WrittenFile> OutputDir::files() const {
  std::lock_guard lock(mutex_);
  std::vector<WrittenFile> v = files_;
  std::sort(v.begin(), v.end(), [](const WrittenFile& a, const WrittenFile& b) { return a.path < b.path; });
  return v;
}

std::string read_file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open for reading");
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

}  // namespace worldsmith::exporters
