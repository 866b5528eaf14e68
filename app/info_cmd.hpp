// `softcontact info FILE` (a mesh file's or a scene's statistics as JSON on stdout) and
// `softcontact mesh --shape` (a procedural shape meshed, its statistics, optionally written).
#pragma once
#include <string>
#include <vector>

namespace app {

int run_info(const std::string& file, const std::vector<std::string>& sets);
int run_mesh_shape(const std::string& shape, double h, const std::string& mesher, const std::string& out);

}  // namespace app
