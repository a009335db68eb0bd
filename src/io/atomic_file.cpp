// Atomic output: a uniquely named temporary beside the target, renamed over it on success.
// SPDX-License-Identifier: GPL-3.0-or-later
#include "io/io_detail.hpp"

#include <cerrno>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace primrecon::io::detail {

namespace {

std::string parent_directory(const std::string& path) {
  const std::size_t slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

mode_t default_mode() {
  // umask can only be read by setting it; done once, before any worker threads write files.
  static const mode_t mask = [] {
    const mode_t m = ::umask(022);
    ::umask(m);
    return m;
  }();
  return 0666 & ~mask;
}

}  // namespace

AtomicFile::AtomicFile(const std::string& path) : path_(path) {
  const std::string dir = parent_directory(path);
  struct stat st {};
  if (::stat(dir.c_str(), &st) != 0)
    throw UsageError(fmt::format("{}: cannot write: the directory '{}' does not exist", path, dir));
  if (!S_ISDIR(st.st_mode)) throw UsageError(fmt::format("{}: cannot write: '{}' is not a directory", path, dir));
  if (::access(dir.c_str(), W_OK) != 0)
    throw UsageError(fmt::format("{}: cannot write: the directory '{}' is not writable", path, dir));
  mode_t mode = default_mode();
  if (::stat(path.c_str(), &st) == 0) {
    // Renaming over a device or a directory would replace it: refuse.
    if (!S_ISREG(st.st_mode)) throw UsageError(fmt::format("{}: cannot write: it exists and is not a regular file", path));
    mode = st.st_mode & 07777;
  }
  temp_ = path + ".tmp-XXXXXX";
  fd_ = ::mkstemp(temp_.data());
  if (fd_ < 0) throw UsageError(fmt::format("{}: cannot create a file in '{}': {}", path, dir, std::strerror(errno)));
  ::fchmod(fd_, mode);
  buffer_.resize(std::size_t(4) << 20);
}

AtomicFile::~AtomicFile() {
  if (committed_) return;
  if (fd_ >= 0) ::close(fd_);
  ::unlink(temp_.c_str());
}

void AtomicFile::write_direct(const void* data, std::size_t n) {
  const char* p = static_cast<const char*>(data);
  while (n > 0) {
    const ssize_t w = ::write(fd_, p, std::min<std::size_t>(n, std::size_t(1) << 30));
    if (w < 0) {
      if (errno == EINTR) continue;
      throw InputError(fmt::format("{}: write failed: {}", path_, std::strerror(errno)));
    }
    p += w;
    n -= std::size_t(w);
  }
}

void AtomicFile::flush() {
  write_direct(buffer_.data(), used_);
  used_ = 0;
}

void AtomicFile::commit() {
  flush();
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) throw InputError(fmt::format("{}: write failed: {}", path_, std::strerror(errno)));
  if (::rename(temp_.c_str(), path_.c_str()) != 0)
    throw UsageError(fmt::format("{}: cannot replace the file: {}", path_, std::strerror(errno)));
  committed_ = true;
}

}  // namespace primrecon::io::detail
