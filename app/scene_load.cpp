#include "app/scene_load.hpp"

#include <iostream>

namespace app {

void print_warnings(const sim::Scene& s) {
  for (const std::string& w : s.warnings) std::cerr << "softcontact: warning: " << w << "\n";
}

sim::Scene load_scene(const std::string& file, const std::vector<std::string>& sets) {
  sim::Scene s = sim::load_scene(file, sets);
  print_warnings(s);
  return s;
}

}  // namespace app
