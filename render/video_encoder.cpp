#include "video_encoder.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "sim/io/process.hpp"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "sim/base/types.hpp"


namespace render {

namespace fs = std::filesystem;

namespace {

std::string extension(const std::string& path) {
  std::string e = fs::path(path).extension().string();
  for (auto& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

// The encoder's arguments by container: a widely playable default for each.
std::vector<std::string> codec_args(const std::string& ext) {
  if (ext == ".mp4")  // H.264 needs even sizes; yuv420p for every player; the index up front
    return {"-vf",       "pad=ceil(iw/2)*2:ceil(ih/2)*2",
            "-c:v",      "libx264",
            "-preset",   "veryfast",
            "-crf",      "18",
            "-pix_fmt",  "yuv420p",
            "-movflags", "+faststart",
            "-f",        "mp4"};
  if (ext == ".webm")
    return {"-c:v", "libvpx-vp9", "-deadline", "realtime", "-cpu-used", "8",       "-row-mt", "1",
            "-b:v", "0",          "-crf",      "32",       "-pix_fmt",  "yuv420p", "-f",      "webm"};
  return {"-vf", "split[a][b];[a]palettegen=stats_mode=diff[p];[b][p]paletteuse=dither=bayer", "-loop", "0", "-f",
          "gif"};
}

}  // namespace

std::string VideoEncoder::check(const std::string& path) {
  const std::string ext = extension(path);
  if (ext != ".mp4" && ext != ".webm" && ext != ".gif")
    throw sim::InputError("--video " + path + ": expected a file ending in .mp4, .webm or .gif");
  fs::path dir = fs::path(path).parent_path();
  if (dir.empty()) dir = ".";
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw sim::InputError("--video " + path + ": the folder " + dir.string() + " does not exist");
  if (access(dir.c_str(), W_OK) != 0)
    throw sim::InputError("--video " + path + ": the folder " + dir.string() + " is not writable");
  const std::string ff = sim::find_on_path("ffmpeg");
  if (ff.empty())
    throw sim::InputError(
        "--video: ffmpeg not found on PATH (Debian: apt-get install ffmpeg; `make demo` installs it)");
  return ff;
}

VideoEncoder::VideoEncoder(std::string path, int width, int height, double fps)
    : path_(std::move(path)), width_(width), height_(height) {
  const std::string ff = check(path_);
  const fs::path p(path_);
  tmp_ = (p.parent_path() / ("." + p.stem().string() + ".partial-" + std::to_string(getpid()) + p.extension().string()))
             .string();
  char logname[] = "/tmp/softcontact-ffmpeg-XXXXXX";
  const int logfd = mkstemp(logname);
  if (logfd < 0) throw std::runtime_error("video: cannot create ffmpeg's log file");
  log_ = logname;
  int sv[2];
  if (socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv) != 0) {
    close(logfd);
    throw std::runtime_error(std::string("video: socketpair: ") + std::strerror(errno));
  }
  char rate[64], size[64];
  std::snprintf(rate, sizeof rate, "%.9g", fps);
  std::snprintf(size, sizeof size, "%dx%d", width, height);
  std::vector<std::string> args = {ff,         "-hide_banner", "-loglevel", "error", "-nostdin", "-y", "-f", "rawvideo",
                                   "-pix_fmt", "rgba",         "-s",        size,    "-r",       rate, "-i", "pipe:0"};
  for (auto& a : codec_args(extension(path_))) args.push_back(a);
  args.push_back("-r");
  args.push_back(rate);
  args.push_back(tmp_);
  // Started from the thread that finishes it (the run's), so its parent-death signal holds.
  pid_ = sim::start_process(args, ".", sv[1], logfd);
  close(sv[1]);
  close(logfd);
  if (pid_ < 0) {
    const int err = errno;
    close(sv[0]);
    pid_ = -1;
    std::remove(log_.c_str());
    throw std::runtime_error("video: cannot start " + ff + ": " + std::strerror(err));
  }
  fd_ = sv[0];
}

long long VideoEncoder::packets_in(const std::string& file) const {
  const std::string probe = sim::find_on_path("ffprobe");
  if (probe.empty()) return -1;  // Debian's ffmpeg package has it; without it the exit status must do
  const int rc = sim::run_process({probe, "-v", "error", "-select_streams", "v:0", "-count_packets", "-show_entries",
                                   "stream=nb_read_packets", "-of", "csv=p=0", file},
                                  ".", log_);
  std::ifstream in(log_);
  long long n = 0;
  if (rc != 0 || !(in >> n)) return 0;  // unreadable: no frame
  return n;
}

VideoEncoder::~VideoEncoder() {
  if (!done_) abort();
}

void VideoEncoder::abort() {
  if (fd_ >= 0) close(fd_), fd_ = -1;
  if (pid_ > 0) {
    kill(pid_, SIGKILL);
    int st = 0;
    while (waitpid(pid_, &st, 0) < 0 && errno == EINTR) {}
    pid_ = -1;
  }
  std::remove(tmp_.c_str());
  if (!log_.empty()) std::remove(log_.c_str()), log_.clear();
  done_ = true;
}

void VideoEncoder::write(const Image& img) {
  if (done_ || fd_ < 0) throw std::runtime_error("video: the encoder has finished");
  if (img.width != width_ || img.height != height_)
    throw std::runtime_error("video: a frame of another size than the video's");
  const char* p = reinterpret_cast<const char*>(img.rgba.data());
  size_t left = img.rgba.size();
  while (left > 0) {
    const ssize_t n = send(fd_, p, left, MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      std::string msg = "video: ffmpeg stopped reading frames";
      finish();  // collects its message and throws
      throw std::runtime_error(msg);
    }
    p += n, left -= static_cast<size_t>(n);
  }
  ++frames_;
}

void VideoEncoder::finish() {
  if (done_) return;
  if (fd_ >= 0) close(fd_), fd_ = -1;
  int st = 0;
  while (pid_ > 0 && waitpid(pid_, &st, 0) < 0 && errno == EINTR) {}
  pid_ = -1;
  std::string last;
  {
    std::ifstream in(log_);
    for (std::string l; std::getline(in, l);)
      if (!l.empty()) last = l;
  }
  const bool ok = WIFEXITED(st) && WEXITSTATUS(st) == 0 && frames_ > 0;
  if (!ok) {
    abort();
    throw std::runtime_error("video " + path_ + ": ffmpeg failed" + (last.empty() ? "" : ": " + last));
  }
  // ffmpeg can exit 0 when its writes failed (a full disk: an MP4 without its index, a WebM cut
  // short): the file is read back, and must hold every frame sent.
  const long long in_file = packets_in(tmp_);
  if (in_file >= 0 && in_file != frames_) {
    abort();
    throw std::runtime_error("video " + path_ + ": the file ffmpeg wrote holds " + std::to_string(in_file) + " of " +
                             std::to_string(frames_) + " frames (a full disk?)");
  }
  std::error_code ec;
  fs::rename(tmp_, path_, ec);
  std::remove(log_.c_str()), log_.clear();
  done_ = true;
  if (ec) {
    std::remove(tmp_.c_str());
    throw std::runtime_error("video " + path_ + ": cannot move the finished file into place: " + ec.message());
  }
}

}  // namespace render
