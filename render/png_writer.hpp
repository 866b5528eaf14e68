// Asynchronous PNG sequence writer: encodes and writes frames on a worker thread while the
// simulation goes on. In: (path, image) pairs. Out: complete files, each written atomically, and
// each frame fed to a video encoder when one is set (an empty path: the video only).
// Invariants: at most `capacity` frames wait (push blocks beyond); an I/O error is rethrown on
// the next push() or finish(); finish() returns only when every accepted frame is on disk.
#pragma once
#include <mutex>
#include <string>
#include <vector>

#include "image.hpp"
#include "sim/base/serial_worker.hpp"

namespace render {

class VideoEncoder;

class PngWriter {
 public:
  explicit PngWriter(size_t capacity = 4);
  void push(std::string path, Image img);
  // Every frame pushed from now on also goes to `v` (on the writer's thread, in order); v outlives
  // finish().
  void set_video(VideoEncoder* v) { video_ = v; }
  void finish() { worker_.finish(); }
  // A written frame's image, for its storage (Renderer::render_into), or an empty one: a frame
  // sequence then reuses a few buffers instead of allocating (and faulting in) one per frame.
  Image spare();
  // After finish(): the total time spent encoding and writing, and the files written.
  double encode_ms() const { return encode_ms_; }
  long long frames_written() const { return written_; }

 private:
  std::mutex m_;                // guards spare_
  std::vector<Image> spare_;    // written images, at most capacity + 1
  size_t cap_;
  double encode_ms_ = 0;        // the worker's, read after finish()
  long long written_ = 0;       // the worker's, read after finish()
  VideoEncoder* video_ = nullptr;
  sim::SerialWorker worker_;    // last: its jobs use the members above
};

}  // namespace render
