// A run as a ParaView time series: per frame one .vtu a body (its deformed tets, with point data
// colliding / border / stage4 flags as UInt8 0/1, the response force in N, the displacement from
// rest in m) and the probe as a triangulated sphere; a .pvd collection names them by time, one part
// a body and the probe last. VTK XML, raw appended Float64/Int64 data, little endian; every file
// written atomically, the .pvd again after each frame (an interrupted run leaves a usable series).
// The files are written on a thread of the series' own, in frame order, while the run steps on.
#pragma once
#include <string>
#include <vector>

#include "sim/base/serial_worker.hpp"
#include "sim/io/scene.hpp"
#include "sim/snapshot.hpp"

namespace app {

class VtkSeries {
 public:
  // dir: created if missing. The bodies' rest meshes (world space) and tets come from the scene.
  VtkSeries(std::string dir, const sim::Scene& scene);
  // Queues the frame's files (the snapshot is copied); a write error of an earlier frame is
  // thrown here, and by finish().
  void write_frame(int frame, sim::FrameSnapshot snap);
  void finish() { worker_.finish(); }  // returns when every queued frame is on disk
  const std::string& pvd() const { return pvd_; }

 private:
  void write_now(int frame, const sim::FrameSnapshot& snap);
  std::string dir_, pvd_;
  std::vector<sim::TetMesh> rest_;
  std::vector<std::string> names_;
  std::string collection_;  // the .pvd's DataSet lines so far (the worker's)
  sim::SerialWorker worker_{2};  // last: its jobs use the members above
};

// The .vtu text of one body of a frame: its points, tets T (#T×4), the colliding, border and
// stage-4 flags and the force per point, and displacement (empty force / displacement: zeros).
std::string vtu_tets(const sim::BodySnapshot& b, const sim::MatX4i& T, const sim::MatX3& displacement, double t);
// A sphere of `radius` at `centre` as triangles (.vtu).
std::string vtu_sphere(const sim::Vec3& centre, double radius, double t);

}  // namespace app
