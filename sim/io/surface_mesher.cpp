#include "sim/io/surface_mesher.hpp"
#include "sim/io/scene.hpp"

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>

#include "sim/io/atomic_file.hpp"
#include "sim/io/read_file.hpp"
#include "sim/base/types.hpp"
#include "sim/io/mesh_io.hpp"

namespace sim {

namespace {
std::atomic<SurfaceMesher> g_mesher{nullptr};
}

void register_surface_mesher(SurfaceMesher m) { g_mesher = m; }

TetMesh mesh_surface(const SurfaceMesh& s, const VolumeMeshOptions& opt, const std::string& name) {
  const SurfaceMesher m = g_mesher.load();
  if (!m)
    throw InputError(name +
                     ": meshing a surface needs TetGen, which this build leaves out "
                     "(configure with -DSOFTCONTACT_TETGEN=ON; TetGen is AGPL-3)");
  return m(s, opt, name);
}

double unit_scale(const std::string& u) {
  if (u == "m") return 1.0;
  if (u == "cm") return 0.01;
  if (u == "mm") return 0.001;
  throw InputError("units: expected m, cm or mm, found '" + u + "'");
}

std::string default_mesh_cache() {
  if (const char* c = std::getenv("SOFTCONTACT_CACHE")) return c;
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) return std::string(x) + "/softcontact";
  if (const char* h = std::getenv("HOME"); h && *h) return std::string(h) + "/.cache/softcontact";
  return "";
}

double expected_tets(double volume, double max_edge) {
  if (!(max_edge > 0)) return 0;
  return 3.0 * volume / (max_edge * max_edge * max_edge / (6.0 * std::sqrt(2.0)));
}

SurfaceVolume mesh_surface_file(const std::string& path, double scale, const VolumeMeshOptions& opt,
                                const std::string& cache_dir) {
  namespace fs = std::filesystem;
  SurfaceVolume out;
  const std::string bytes = read_binary_file(path);
  // The key: the file's bytes, the scale and every option, with the key's format version.
  std::ostringstream k;
  k.precision(17);
  k << "v1 " << scale << " " << opt.max_edge << " " << opt.quality << " " << opt.min_dihedral;
  const std::string ks = k.str();
  uint64_t h = fnv1a(bytes.data(), bytes.size(), kFnvOffset);
  h = fnv1a(ks.data(), ks.size(), h);
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  const std::string stem = cache_dir.empty() ? "" : (fs::path(cache_dir) / (std::string("surface-") + hex)).string();
  SurfaceMesh s = parse_surface(bytes, path);
  s.V *= scale;
  out.surface = check_and_repair_surface(s, path);
  if (const double n = expected_tets(out.surface.volume, opt.max_edge); n > double(opt.max_tets)) {
    char b[320];
    std::snprintf(b, sizeof b,
                  ": max_edge %g m would make about %.3g tets (%.3g m³ enclosed), over the limit of %lld; "
                  "a larger max_edge, or raise the limit with %s",
                  opt.max_edge, n, out.surface.volume, opt.max_tets, opt.max_tets_flag.c_str());
    throw InputError(path + b);
  }
  // An entry's stamp (written last) names its key and the hashes of its .node and .ele as
  // written: a file swapped in, edited or cut short makes it stale, and it is meshed again.
  auto stamp_of = [&] {
    auto hash_of = [](const std::string& p) {
      const std::string b = read_binary_file(p, size_t(1) << 31);
      return hash_hex(fnv1a(b.data(), b.size()));
    };
    return std::string("softcontact mesh cache entry v1\nkey ") + hex + "\nnode " + hash_of(stem + ".node") +
           "\nele " + hash_of(stem + ".ele") + "\n";
  };
  if (!stem.empty() && fs::exists(stem + ".ele") && fs::exists(stem + ".node") && fs::exists(stem + ".stamp")) {
    try {
      if (read_text_file(stem + ".stamp") == stamp_of()) {
        out.mesh = read_tetgen(stem + ".node");
        out.from_cache = true;
        out.cache_file = stem + ".node";
        return out;
      }
    } catch (const InputError&) {  // a damaged cache entry: mesh again and overwrite it
    }
  }
  out.mesh = mesh_surface(s, opt, path);
  if (!stem.empty()) {
    std::error_code ec;
    fs::create_directories(cache_dir, ec);
    try {
      write_tetgen(stem, out.mesh);  // .node then .ele, each atomically
      write_file_atomic(stem + ".stamp", stamp_of());
      out.cache_file = stem + ".node";
    } catch (const std::exception&) {  // an unwritable cache costs a re-mesh next time, nothing else
    }
  }
  return out;
}

}  // namespace sim
