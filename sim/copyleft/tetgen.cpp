#include "sim/copyleft/tetgen.hpp"

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "sim/io/atomic_file.hpp"
#include "sim/io/process.hpp"
#include "sim/io/read_file.hpp"
#include "sim/io/mesh_io.hpp"

namespace sim::copyleft {

namespace fs = std::filesystem;

namespace {
// A private folder under TMPDIR for one run, removed on every way out.
struct TempDir {
  fs::path path;
  TempDir() {
    const char* t = std::getenv("TMPDIR");
    std::string tmpl = std::string(t && *t ? t : "/tmp") + "/softcontact-tetgen-XXXXXX";
    if (!mkdtemp(tmpl.data())) throw InputError("tetgen: cannot create a temporary folder under " + tmpl);
    path = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

std::string first_line(const std::string& text) {
  // TetGen prints "Opening in.smesh." first; the first other non-empty line says what went wrong.
  std::istringstream ss(text);
  std::string l, first;
  while (std::getline(ss, l)) {
    if (l.empty() || l.rfind("Opening ", 0) == 0) continue;
    return l.substr(0, 200);
  }
  return "no output";
}
}  // namespace

TetMesh mesh_with_tetgen(const SurfaceMesh& s, const VolumeMeshOptions& opt, const std::string& name) {
  const std::string exe = find_on_path("tetgen");
  if (exe.empty())
    throw InputError(name + ": meshing a surface needs the tetgen executable: apt-get install tetgen (TetGen, AGPL-3)");
  if (!(opt.quality >= 1.1)) throw InputError(name + ": quality: expected a radius-edge ratio >= 1.1");
  TempDir dir;
  write_file_atomic((dir.path / "in.smesh").string(), to_smesh(s));
  std::ostringstream sw;
  // -p a piecewise-linear complex, -q radius-edge ratio / min dihedral, -a max volume, -z 0-based
  // output, -Q quiet, -F no .face and .edge files (-E would drop the .ele).
  sw.precision(6);
  sw << "-pq" << opt.quality << "/" << opt.min_dihedral;
  if (opt.max_edge > 0) sw << "a" << std::pow(opt.max_edge, 3) / (6 * std::sqrt(2.0));
  sw << "zQF";
  const std::string log = (dir.path / "tetgen.log").string();
  const int rc = run_process({exe, sw.str(), "in.smesh"}, dir.path.string(), log);
  std::string out;
  try {
    out = read_text_file(log);
  } catch (const InputError&) {}
  if (rc != 0 || !fs::exists(dir.path / "in.1.ele"))
    throw InputError(name + ": tetgen " + sw.str() + " failed (exit " + std::to_string(rc) + "): " + first_line(out));
  return read_tetgen((dir.path / "in.1.node").string());
}

void register_tetgen() { register_surface_mesher(&mesh_with_tetgen); }

}  // namespace sim::copyleft
