#include "sim/io/atomic_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace sim {
namespace {
[[noreturn]] void fail(const std::string& path, const char* what, int err) {
  throw std::runtime_error(path + ": " + what + ": " + std::strerror(err));
}

void write_all(int fd, std::string_view bytes, const std::string& path, const std::string& cleanup) {
  size_t done = 0;
  while (done < bytes.size()) {
    ssize_t w = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (w < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      if (!cleanup.empty()) ::unlink(cleanup.c_str());
      fail(path, "cannot write", err);
    }
    done += static_cast<size_t>(w);
  }
}
}  // namespace

void write_file_atomic(const std::string& path, std::string_view bytes) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  // Preferred: an unnamed file in the target folder (O_TMPFILE), linked in only when complete,
  // so a process killed at any moment (even SIGKILL) leaves no partial or temporary file.
  std::string dir = std::filesystem::path(path).parent_path().string();
  if (dir.empty()) dir = ".";
  int fd = ::open(dir.c_str(), O_TMPFILE | O_WRONLY | O_CLOEXEC, 0644);
  if (fd >= 0) {
    write_all(fd, bytes, path, "");
    const std::string proc = "/proc/self/fd/" + std::to_string(fd);
    // Link straight to the final name when it is free; else to a temp name, then rename over.
    if (::linkat(AT_FDCWD, proc.c_str(), AT_FDCWD, path.c_str(), AT_SYMLINK_FOLLOW) == 0) {
      ::close(fd);
      return;
    }
    const int err = errno;
    if (err != EEXIST) {
      ::close(fd);
      if (err != ENOENT && err != EPERM && err != EACCES) fail(path, "cannot link into place", err);
      fd = -1;  // /proc unavailable or linking refused: fall back to the named temp file
    } else {
      ::unlink(tmp.c_str());
      const bool ok = ::linkat(AT_FDCWD, proc.c_str(), AT_FDCWD, tmp.c_str(), AT_SYMLINK_FOLLOW) == 0;
      const int lerr = errno;
      ::close(fd);
      if (!ok) fail(path, "cannot link into place", lerr);
      if (std::rename(tmp.c_str(), path.c_str()) != 0) {
        const int rerr = errno;
        ::unlink(tmp.c_str());
        fail(path, "cannot rename into place", rerr);
      }
      return;
    }
  } else if (errno != EOPNOTSUPP && errno != EISDIR && errno != EINVAL) {
    fail(path, "cannot write", errno);
  }
  // Fallback (file systems without O_TMPFILE): a named temp file, then rename.
  fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail(path, "cannot write", errno);
  write_all(fd, bytes, path, tmp);
  if (::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    fail(path, "cannot write", err);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    fail(path, "cannot rename into place", err);
  }
}

}  // namespace sim
