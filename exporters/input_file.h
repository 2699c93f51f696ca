// Files named by the user are read only when they are regular files once
// symlinks are followed: a FIFO would block the reader forever, a device or a
// file of /proc or /sys has no fixed contents to read and hash.
#pragma once
#include <linux/magic.h>
#include <sys/stat.h>
#include <sys/vfs.h>

#include <string>

namespace worldsmith::exporters {

namespace input_file_detail {
inline std::string kind(bool stat_ok, const struct stat& st, bool statfs_ok, const struct statfs& fs) {
  if (!stat_ok) return "";  // missing or unreadable: opening it says which
  if (S_ISDIR(st.st_mode)) return "a directory";
  if (S_ISFIFO(st.st_mode)) return "a FIFO";
  if (S_ISSOCK(st.st_mode)) return "a socket";
  if (S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode)) return "a device";
  if (!S_ISREG(st.st_mode)) return "a special file";
  if (statfs_ok && (fs.f_type == PROC_SUPER_MAGIC || fs.f_type == SYSFS_MAGIC)) return "a file of /proc or /sys";
  return "";
}
}  // namespace input_file_detail

// "" for a regular file (or one that cannot be looked at); otherwise what it is, for "expected a regular file, got
// ...".
inline std::string irregular_file(const std::string& path) {
  struct stat st {};
  struct statfs fs {};
  const bool stat_ok = ::stat(path.c_str(), &st) == 0;
  return input_file_detail::kind(stat_ok, st, stat_ok && ::statfs(path.c_str(), &fs) == 0, fs);
}
inline std::string irregular_file(int fd) {
  struct stat st {};
  struct statfs fs {};
  const bool stat_ok = ::fstat(fd, &st) == 0;
  return input_file_detail::kind(stat_ok, st, stat_ok && ::fstatfs(fd, &fs) == 0, fs);
}

}  // namespace worldsmith::exporters
