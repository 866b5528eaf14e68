// Frames → a video file, encoded by Debian's ffmpeg: a child process fed raw RGBA frames over a
// socket (send with MSG_NOSIGNAL: an encoder that dies is an error here, never a SIGPIPE).
// In: the output path (.mp4 H.264, .webm VP9, .gif with a generated palette), the frame size and
// rate, then frames in order. Out: the file, complete or absent: ffmpeg writes a hidden file in
// the same folder, renamed into place once it exits 0. ffmpeg runs in its own process group, so
// Ctrl-C reaches the run (which ends the video cleanly), not the encoder.
#pragma once
#include <sys/types.h>

#include <string>

#include "image.hpp"

namespace render {

class VideoEncoder {
 public:
  // One line naming what is wrong, before any work: the extension, the folder, ffmpeg missing
  // (throws sim::InputError). Returns ffmpeg's path.
  static std::string check(const std::string& path);
  VideoEncoder(std::string path, int width, int height, double fps);  // starts ffmpeg
  ~VideoEncoder();  // unfinished: ffmpeg stopped, the partial file removed
  VideoEncoder(const VideoEncoder&) = delete;
  VideoEncoder& operator=(const VideoEncoder&) = delete;
  void write(const Image& img);  // throws std::runtime_error if ffmpeg failed
  void finish();                 // waits for ffmpeg; throws with its last message if it failed
  long long frames() const { return frames_; }

 private:
  long long packets_in(const std::string& file) const;  // video frames ffprobe counts in it (-1: no ffprobe)
  void abort();
  std::string path_, tmp_, log_;
  int width_, height_;
  int fd_ = -1;
  pid_t pid_ = -1;
  long long frames_ = 0;
  bool done_ = false;
};

}  // namespace render
