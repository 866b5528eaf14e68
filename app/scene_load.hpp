// A scene loaded for a command: sim::load_scene, then its warnings on stderr, one line each
// ("softcontact: warning: file: /pointer: …"). The library itself prints nothing.
#pragma once
#include <string>
#include <vector>

#include "sim/io/scene.hpp"

namespace app {

void print_warnings(const sim::Scene& s);
sim::Scene load_scene(const std::string& file, const std::vector<std::string>& sets = {});

}  // namespace app
