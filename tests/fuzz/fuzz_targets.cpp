// libFuzzer targets for every parser a user's file reaches: the JSON scene loader, each mesh
// reader, diff's CSV reader and the study's result reader (a file the tool reads back). Built by the `fuzz` preset (clang, -fsanitize=fuzzer,address,undefined); run by
// tests/fuzz/run.sh, a bounded time each, seeded from tests/fuzz/corpus/<target>/.
// A target may reject its input only with sim::InputError (the one-line bad-input error); any
// other exception, a crash, a leak or undefined behaviour is a finding.
#include <cstdint>
#include <string>

#include "sim/io/mesh_io.hpp"
#include "sim/io/surface.hpp"
#include "sim/io/scene.hpp"
#ifdef FUZZ_CLI
#include "app/csv_table.hpp"
#include "app/study_result.hpp"
#endif

#ifndef FUZZ_TARGET
#error "define FUZZ_TARGET as scene, gmsh, vtk, tetgen, surface, csv or result"
#endif
#define STR2(x) #x
#define STR(x) STR2(x)

namespace {
void validated(sim::TetMesh m, const char* name) { sim::validate_mesh(m, name); }
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string in(reinterpret_cast<const char*>(data), size);
  const std::string target = STR(FUZZ_TARGET);
  static const bool limited = (sim::set_procedural_mesh_limit(20000), true);  // bounded memory per input
  (void)limited;
  try {
    if (target == "scene") {
      (void)sim::parse_scene_text(in, "/nonexistent/fuzz.json");
    } else if (target == "gmsh") {
      validated(sim::parse_gmsh(in, "fuzz.msh"), "fuzz.msh");
    } else if (target == "surface") {
      // The first byte picks the reader (O: OBJ, P: PLY, else STL); the surface check follows.
      const std::string body = in.empty() ? in : in.substr(1);
      const char k = in.empty() ? 'S' : in[0];
      sim::SurfaceMesh sm = k == 'O'   ? sim::parse_obj(body, "fuzz.obj")
                            : k == 'P' ? sim::parse_ply(body, "fuzz.ply")
                                       : sim::parse_stl(body, "fuzz.stl");
      (void)sim::check_and_repair_surface(sm, "fuzz");
#ifdef FUZZ_CLI
    } else if (target == "csv") {
      (void)app::parse_csv_table(in, "fuzz.csv");
    } else if (target == "result") {
      // A result is refused unless its checksum and stamp match: the first byte 'R' re-stamps a
      // CBOR document with its own checksum and stamp first, so the fuzzer reaches the fields
      // behind them. parse_result never throws: anything thrown is a finding.
      std::string bytes = in.empty() ? in : in.substr(1);
      app::ResultStamp stamp{"plan", 1, "configuration"};
      if (!in.empty() && in[0] == 'R') {
        nlohmann::json j;
        try {
          j = app::result_document(bytes);  // the reader's own bounded parse
        } catch (const std::exception&) {}  // not a document: the bytes go in as they are
        if (j.is_object()) {
          if (j.contains("plan") && j["plan"].is_string()) stamp.plan = j["plan"];
          if (j.contains("job") && j["job"].is_number_integer()) stamp.job = j["job"].get<int>();
          if (j.contains("configuration") && j["configuration"].is_string()) stamp.configuration = j["configuration"];
          j["checksum"] = app::result_checksum(j);
          const std::vector<uint8_t> b = nlohmann::json::to_cbor(j);
          bytes.assign(b.begin(), b.end());
        }
      }
      app::RunData d;
      std::string why;
      (void)app::parse_result(bytes, stamp, d, why);
#endif
    } else if (target == "vtk") {
      validated(sim::parse_vtk(in, "fuzz.vtk"), "fuzz.vtk");
    } else {
      // One input holds both TetGen files: .node text, a NUL byte, .ele text.
      const size_t cut = in.find('\0');
      const std::string node = in.substr(0, cut), ele = cut == std::string::npos ? "" : in.substr(cut + 1);
      validated(sim::parse_tetgen(node, ele, "fuzz.node", "fuzz.ele"), "fuzz.node");
    }
  } catch (const sim::InputError&) {
    // the expected answer to bad input
  }
  return 0;
}
