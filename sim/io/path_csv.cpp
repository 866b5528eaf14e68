#include "sim/io/path_csv.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <sstream>

#include "sim/io/read_file.hpp"

namespace sim {

std::vector<Keyframe> read_path_csv(const std::string& path) {
  std::string text = read_text_file(path, size_t(1) << 28);
  std::vector<Keyframe> keys;
  std::istringstream in(text);
  std::string line;
  int ln = 0;
  while (std::getline(in, line)) {
    ++ln;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    double v[4];
    size_t pos = 0;
    bool ok = true;
    for (int k = 0; k < 4 && ok; ++k) {
      while (pos < line.size() && line[pos] == ' ') ++pos;
      auto r = std::from_chars(line.data() + pos, line.data() + line.size(), v[k]);
      if (r.ec != std::errc() || !std::isfinite(v[k])) {
        ok = false;
        break;
      }
      pos = static_cast<size_t>(r.ptr - line.data());
      while (pos < line.size() && line[pos] == ' ') ++pos;
      if (k < 3) {
        if (pos >= line.size() || line[pos] != ',') {
          ok = false;
          break;
        }
        ++pos;
      } else if (pos != line.size()) {
        ok = false;
      }
    }
    if (!ok) {
      if (keys.empty() && ln == 1 && line.find('t') != std::string::npos) continue;  // header
      throw InputError(path + ":" + std::to_string(ln) + ": expected four finite numbers t,x,y,z");
    }
    if (!(std::max({std::abs(v[1]), std::abs(v[2]), std::abs(v[3])}) <= kMaxCoordinate))
      throw InputError(path + ":" + std::to_string(ln) + ": expected coordinates of magnitude <= 1e9 m");
    keys.push_back({v[0], Vec3(v[1], v[2], v[3])});
  }
  if (keys.empty()) throw InputError(path + ":1: expected at least one row t,x,y,z");
  return keys;
}

}  // namespace sim
