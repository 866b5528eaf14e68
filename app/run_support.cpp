#include "run_support.hpp"

#include "app/writers/step_report.hpp"

#include "sim/io/atomic_file.hpp"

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

std::vector<int> pair_bodies(const sim::Scene& s) {
  std::vector<char> in(s.bodies.size(), 0);
  for (const auto& [a, b] : s.pairs)
    if (b != sim::kProbe && b != a) in[a] = in[b] = 1;
  std::vector<int> r;
  for (size_t i = 0; i < in.size(); ++i)
    if (in[i]) r.push_back(static_cast<int>(i));
  return r;
}

std::string csv_header(const sim::Scene& s) {
  std::string h = "t,fx,fy,fz,f_mag," + step_csv_columns() + ",frame,px,py,pz";
  for (int b : pair_bodies(s)) {
    const std::string& n = s.bodies[b].name;
    h += "," + n + "_fx," + n + "_fy," + n + "_fz";
  }
  return h + "\n";
}

sim::Vec3 net_response(const sim::World& w, int body) {
  const sim::MatX3& R = w.contact(body).response;
  return R.rows() > 0 ? sim::Vec3(R.colwise().sum().transpose()) : sim::Vec3::Zero();
}

void add_haptic_tick(Track& tr, double th, const sim::HapticSample& hs, double state_t, double late_ms) {
  tr.haptic_ms.push_back(hs.ms);
  tr.haptic_f.push_back(hs.force);
  char hl[256];
  std::snprintf(hl, sizeof hl, "%.6f,%.9g,%.9g,%.9g,%.9g,%d,%.9g,%.6f", th, hs.force.x(), hs.force.y(), hs.force.z(),
                hs.force.norm(), hs.n_contacts, hs.max_depth, state_t);
  tr.csv << hl;
  if (late_ms >= 0) {
    std::snprintf(hl, sizeof hl, ",%.4f", late_ms);
    tr.csv << hl;
  }
  tr.csv << "\n";
}

std::string csv_row(const sim::StepReport& r, int frame, const sim::World& w, const std::vector<sim::Vec3>& nets) {
  const sim::Vec3& F = r.probe_force;
  const sim::Vec3 p = w.has_probe() ? w.probe_position() : sim::Vec3::Zero();
  char line[512];
  std::snprintf(line, sizeof line, "%.6f,%.9g,%.9g,%.9g,%.9g", r.t, F.x(), F.y(), F.z(), F.norm());
  std::string row = line;
  append_step_csv(row, r);
  std::snprintf(line, sizeof line, ",%d,%.9g,%.9g,%.9g", frame, p.x(), p.y(), p.z());
  row += line;
  for (const sim::Vec3& net : nets) {
    std::snprintf(line, sizeof line, ",%.9g,%.9g,%.9g", net.x(), net.y(), net.z());
    row += line;
  }
  return row + "\n";
}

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
