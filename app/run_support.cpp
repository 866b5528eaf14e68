#include "run_support.hpp"

#include "sim/base/atomic_file.hpp"

namespace app {
namespace fs = std::filesystem;
using nlohmann::json;

std::string hex64(uint64_t h) { return sim::hash_hex(h); }

json times_json(const sim::StageTimes& s, double render_ms, double encode_ms, double total_ms) {
  return {{"detect", s.detect},
          {"depth", s.depth},
          {"penalty", s.penalty},
          {"stage3", s.stage3},
          {"stage4", s.stage4},
          {"integrate", s.integrate},
          {"integrate_phases", {{"rotate", s.model.rotate}, {"assemble", s.model.assemble}, {"solve", s.model.solve}}},
          {"render", render_ms},
          {"encode", encode_ms},
          {"total", total_ms}};
}

std::string frame_name(int f) {
  char name[32];
  std::snprintf(name, sizeof name, "frame_%05d.png", f);
  return name;
}

std::string csv_header() { return "t,fx,fy,fz,f_mag,n_colliding,n_border,n_stage4,max_depth\n"; }

void write_continuity(const std::vector<std::unique_ptr<Track>>& tracks, const std::vector<analysis::Continuity>& cont,
                      const fs::path& out) {
  std::ostringstream os;
  os << "method,max_jump_N,rms_jump_N,mean_force_N,max_force_N,rms_jump_over_mean,samples\n";
  for (size_t i = 0; i < tracks.size(); ++i) {
    const Track* tr = tracks[i].get();
    const analysis::Continuity& c = cont[i];
    char line[256];
    std::snprintf(line, sizeof line, "%s,%.9g,%.9g,%.9g,%.9g,%.6g,%d\n", tr->name.c_str(), c.max_jump, c.rms_jump,
                  c.mean_force, c.max_force, c.mean_force > 0 ? c.rms_jump / c.mean_force : 0.0, c.samples);
    os << line;
  }
  sim::write_file_atomic((out / "force_continuity.csv").string(), os.str());
}

}  // namespace app
