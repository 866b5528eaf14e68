#include "diff.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <vector>

#include "sim/io/read_file.hpp"
#include "sim/base/types.hpp"
#include "sim/io/json_reader.hpp"
#include "sim/io/scene.hpp"
#include "app/csv_table.hpp"
#include "study_knobs.hpp"
#ifdef SOFTCONTACT_HAVE_RENDER
#include "render/image_diff.hpp"
#endif

namespace app {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

bool ends_with(const std::string& s, const std::string& e) {
  return s.size() >= e.size() && s.compare(s.size() - e.size(), e.size(), e) == 0;
}

bool close(double a, double b, const DiffCliOptions& o) {
  if (std::isnan(a) || std::isnan(b)) return std::isnan(a) && std::isnan(b);
  return a == b || std::abs(a - b) <= o.atol + o.rtol * std::abs(b);
}

std::string g(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.9g", v);
  return b;
}

// --- images -----------------------------------------------------------------------------------
#ifdef SOFTCONTACT_HAVE_RENDER
render::DiffOptions image_options(const DiffCliOptions& o) {
  render::DiffOptions d;
  d.threshold = o.threshold;
  d.detect_antialiasing = o.detect_antialiasing;
  d.max_pixels = o.max_pixels;
  d.max_fraction = o.max_fraction;
  return d;
}

// "N of M pixels differ (…)": the line both a pair and a folder print.
std::string image_line(const render::DiffResult& r, long long n) {
  char b[256];
  std::snprintf(b, sizeof b,
                "%lld of %lld pixels differ (%.4f%%), %lld anti-aliased forgiven, largest colour distance %.3f",
                r.differing, n, 100 * r.fraction, r.antialiased, r.max_delta);
  return b;
}

// One pair; the diff image to `out` when given. Returns whether they match; `line` says how.
bool compare_png(const std::string& a, const std::string& b, const DiffCliOptions& o, const std::string& out,
                 std::string& line) {
  const render::Image A = render::read_png(a), B = render::read_png(b);
  render::Image d;
  const render::DiffResult r = render::compare_images(A, B, image_options(o), out.empty() ? nullptr : &d);
  if (!r.same_size) {
    line = "sizes " + std::to_string(A.width) + "x" + std::to_string(A.height) + " and " + std::to_string(B.width) +
           "x" + std::to_string(B.height);
    return false;
  }
  if (!out.empty() && !r.match) render::write_png(out, d);
  line = image_line(r, static_cast<long long>(A.width) * A.height);
  return r.match;
}

std::string limits(const DiffCliOptions& o) {
  char b[160];
  std::snprintf(b, sizeof b, "threshold %.3g, at most %lld pixels or %.4g%%%s", o.threshold, o.max_pixels,
                100 * o.max_fraction, o.detect_antialiasing ? "" : ", anti-aliasing counted");
  return b;
}
#endif

// --- forces.csv -------------------------------------------------------------------------------
using Csv = CsvTable;

Csv read_csv(const std::string& path) { return parse_csv_table(sim::read_text_file(path), path); }

// The first column the two headers disagree on, as a line: by position, with both names.
std::string header_difference(const Csv& A, const Csv& B, const std::string& a, const std::string& b) {
  const size_t n = std::min(A.head.size(), B.head.size());
  for (size_t c = 0; c < n; ++c)
    if (A.head[c] != B.head[c])
      return "columns differ at column " + std::to_string(c + 1) + ": '" + A.head[c] + "' in " + a + ", '" + B.head[c] +
             "' in " + b + " (" + std::to_string(A.head.size()) + " and " + std::to_string(B.head.size()) + " columns)";
  const bool a_longer = A.head.size() > B.head.size();
  return "columns differ: " + std::to_string(A.head.size()) + " in " + a + ", " + std::to_string(B.head.size()) +
         " in " + b + "; column " + std::to_string(n + 1) + " '" + (a_longer ? A.head[n] : B.head[n]) + "' only in " +
         (a_longer ? a : b);
}

// Returns whether they match; `line` names the first difference and the largest one.
bool compare_csv(const std::string& a, const std::string& b, const DiffCliOptions& o, std::string& line) {
  const Csv A = read_csv(a), B = read_csv(b);
  if (A.head != B.head) {
    line = header_difference(A, B, a, b);
    return false;
  }
  long long bad_rows = 0;
  std::string first;
  double worst = 0, worst_d = 0;  // the largest |Δ| measured in tolerances, and that |Δ|
  std::string worst_col;
  const size_t n = std::min(A.rows.size(), B.rows.size());
  for (size_t r = 0; r < n; ++r) {
    bool bad = false;
    for (size_t c = 0; c < A.head.size(); ++c) {
      const std::string &x = A.rows[r][c], &y = B.rows[r][c];
      const double dx = to_number(x), dy = to_number(y);
      const bool numeric = !std::isnan(dx) && !std::isnan(dy);
      const bool same = numeric ? close(dx, dy, o) : x == y;
      const double excess = numeric ? std::abs(dx - dy) / (o.atol + o.rtol * std::abs(dy) + 1e-300) : 0;
      if (excess > worst) worst = excess, worst_d = std::abs(dx - dy), worst_col = A.head[c];
      if (same) continue;
      if (first.empty())
        first = "first at line " + std::to_string(A.row_line[r]) + " (" + A.head[0] + " = " + A.rows[r][0] + "), column " +
                A.head[c] + ": " + x + " against " + y;
      bad = true;
    }
    bad_rows += bad;
  }
  if (A.rows.size() != B.rows.size()) {
    line = std::to_string(A.rows.size()) + " rows against " + std::to_string(B.rows.size()) +
           (first.empty() ? "" : "; " + std::to_string(bad_rows) + " of the shared rows differ, " + first);
    return false;
  }
  const std::string largest =
      worst > 0 ? "largest |Δ| against its tolerance " + g(worst_d) + " (" + worst_col + ")" : "largest |Δ| 0";
  char tol[96];
  std::snprintf(tol, sizeof tol, "rtol %g, atol %g", o.rtol, o.atol);
  if (bad_rows) {
    line = std::to_string(bad_rows) + " of " + std::to_string(n) + " rows differ beyond " + tol + ", " + first + "; " +
           largest;
    return false;
  }
  line = std::to_string(n) + " rows × " + std::to_string(A.head.size()) + " columns within " + tol + "; " + largest;
  return true;
}

// --- run.json ---------------------------------------------------------------------------------
// What two runs may differ in without differing: wall and step times, where and by what they were made
// (the overrides too: their effect is in scene_document, which is compared).
const std::set<std::string> kVolatile = {
    "wall_ms", "scene",        "scene_dir", "overrides", "backend",  "resumed_from_frame",
    "version", "command_line", "machine",   "date",      "haptic_ms", "step_ms"};

void compare_json(const json& a, const json& b, const std::string& ptr, const DiffCliOptions& o,
                  std::vector<std::string>& out) {
  if (a.is_number() && b.is_number()) {
    if (!close(a.get<double>(), b.get<double>(), o))
      out.push_back(ptr + ": " + g(a.get<double>()) + " against " + g(b.get<double>()));
    return;
  }
  if (a.is_object() && b.is_object()) {
    std::set<std::string> keys;
    for (auto it = a.begin(); it != a.end(); ++it) keys.insert(it.key());
    for (auto it = b.begin(); it != b.end(); ++it) keys.insert(it.key());
    for (const auto& k : keys) {
      if (kVolatile.count(k)) continue;
      const std::string p = ptr + "/" + k;
      if (!a.contains(k) || !b.contains(k))
        out.push_back(p + ": only in " + std::string(a.contains(k) ? "the first" : "the second"));
      else compare_json(a[k], b[k], p, o, out);
    }
    return;
  }
  if (a.is_array() && b.is_array() && a.size() == b.size()) {
    for (size_t i = 0; i < a.size(); ++i) compare_json(a[i], b[i], ptr + "/" + std::to_string(i), o, out);
    return;
  }
  if (a != b) out.push_back(ptr + ": " + a.dump() + " against " + b.dump());
}

bool compare_run_json(const std::string& a, const std::string& b, const DiffCliOptions& o, std::string& line) {
  // The scene reader's parser: line and column of a syntax error, duplicate keys refused.
  auto load = [](const std::string& f) {
    json j = sim::parse_json_text(sim::read_text_file(f), f);
    if (!j.is_object() || !j.contains("format") || j["format"] != sim::kRunFormat)
      throw sim::InputError(f + ": expected a run's run.json (\"format\": \"" + sim::kRunFormat + "\"), found " +
                            (j.is_object() ? std::string("an object without it") : sim::json_type_name(j)));
    return j;
  };
  std::vector<std::string> d;
  compare_json(load(a), load(b), "", o, d);
  if (d.empty()) {
    line = "every recorded result agrees (wall times, paths and versions aside)";
    return true;
  }
  line = std::to_string(d.size()) + (d.size() == 1 ? " value differs: " : " values differ: ");
  for (size_t i = 0; i < d.size() && i < 3; ++i) line += (i ? "; " : "") + d[i];
  if (d.size() > 3) line += "; …";
  return false;
}

// --- folders ----------------------------------------------------------------------------------
std::set<std::string> frames_in(const fs::path& dir) {
  std::set<std::string> s;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && e.path().filename().string().rfind("frame_", 0) == 0 && e.path().extension() == ".png")
      s.insert(e.path().filename().string());
  return s;
}

int compare_folders(const DiffCliOptions& o) {
#ifdef SOFTCONTACT_HAVE_RENDER
  const std::set<std::string> A = frames_in(o.a), B = frames_in(o.b);
  std::set<std::string> all = A;
  all.insert(B.begin(), B.end());
  if (!o.out.empty()) {
    std::error_code ec;
    fs::create_directories(o.out, ec);
    if (ec || !fs::is_directory(o.out)) throw sim::InputError("--out " + o.out + ": cannot create the folder");
  }
  int differ = 0, only = 0;
  for (const auto& f : all) {
    if (!A.count(f) || !B.count(f)) {
      std::cout << f << ": only in " << (A.count(f) ? o.a : o.b) << "\n";
      ++only;
      continue;
    }
    std::string line;
    const std::string out = o.out.empty() ? "" : (fs::path(o.out) / f).string();
    if (!compare_png((fs::path(o.a) / f).string(), (fs::path(o.b) / f).string(), o, out, line)) {
      std::cout << f << ": " << line << "\n";
      ++differ;
    }
  }
  bool forces_same = true;
  std::string forces;
  if (fs::exists(fs::path(o.a) / "forces.csv") && fs::exists(fs::path(o.b) / "forces.csv")) {
    forces_same =
        compare_csv((fs::path(o.a) / "forces.csv").string(), (fs::path(o.b) / "forces.csv").string(), o, forces);
    if (!forces_same) std::cout << "forces.csv: " << forces << "\n";
  }
  const bool match = differ == 0 && only == 0 && forces_same;
  std::cout << (match ? "match: " : "differ: ") << all.size() << " frames, " << differ << " differ, " << only
            << " on one side only"
            << (forces.empty() ? ""
                : forces_same  ? "; forces.csv agrees"
                               : "; forces.csv differs")
            << " (" << limits(o) << ")\n";
  return match ? 0 : 1;
#else
  (void)o;
  throw sim::InputError("diff: this build has no renderer/PNG support");
#endif
}

}  // namespace

int run_diff(const DiffCliOptions& o) {
  for (const auto* p : {&o.a, &o.b})
    if (!fs::exists(*p)) throw sim::InputError(*p + ": no such file or folder");
  const bool da = fs::is_directory(o.a), db = fs::is_directory(o.b);
  if (da != db) throw sim::InputError("diff: expected two folders or two files, found one of each");
  if (da) return compare_folders(o);
  std::string line;
  bool same = false;
  if (ends_with(o.a, ".csv") && ends_with(o.b, ".csv")) {
    same = compare_csv(o.a, o.b, o, line);
  } else if (ends_with(o.a, ".json") && ends_with(o.b, ".json")) {
    same = compare_run_json(o.a, o.b, o, line);
  } else {
#ifdef SOFTCONTACT_HAVE_RENDER
    same = compare_png(o.a, o.b, o, o.out, line);
    line += " (" + limits(o) + ")";
#else
    throw sim::InputError("diff: this build has no renderer/PNG support");
#endif
  }
  std::cout << (same ? "match: " : "differ: ") << line << "\n";
  return same ? 0 : 1;
}

}  // namespace app
