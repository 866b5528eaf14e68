// Asynchronous PNG sequence writer: encodes and writes frames on a worker thread while the
// simulation goes on. In: (path, image) pairs. Out: complete files, each written atomically, and
// each frame fed to a video encoder when one is set (an empty path: the video only).
// Invariants: at most `capacity` frames wait (push blocks beyond); an I/O error is rethrown on
// the next push() or finish(); finish() returns only when every accepted frame is on disk.
#pragma once
#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "image.hpp"

namespace render {

class VideoEncoder;

class PngWriter {
 public:
  explicit PngWriter(size_t capacity = 4);
  ~PngWriter();
  void push(std::string path, Image img);
  // Every frame pushed from now on also goes to `v` (on the writer's thread, in order); v outlives
  // finish().
  void set_video(VideoEncoder* v) { video_ = v; }
  void finish();
  // A written frame's image, for its storage (Renderer::render_into), or an empty one: a frame
  // sequence then reuses a few buffers instead of allocating (and faulting in) one per frame.
  Image spare();
  double encode_ms() const { return encode_ms_; }  // total time spent encoding + writing
  long long frames_written() const { return written_; }

 private:
  void run();
  std::mutex m_;
  std::condition_variable cv_;
  std::deque<std::pair<std::string, Image>> q_;
  std::vector<Image> spare_;  // written images, at most capacity + 1
  size_t cap_;
  bool stop_ = false, busy_ = false;
  std::exception_ptr err_;
  double encode_ms_ = 0;
  long long written_ = 0;
  VideoEncoder* video_ = nullptr;
  std::thread th_;
};

}  // namespace render
