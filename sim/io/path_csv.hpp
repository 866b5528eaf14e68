// A recorded instrument trajectory for the probe's path: CSV "t,x,y,z" (header optional).
#pragma once
#include <string>
#include <vector>

#include "sim/contact/probe.hpp"

namespace sim {

// Keyframes in file order; errors name the line ("file:N: expected four finite numbers t,x,y,z").
std::vector<Keyframe> read_path_csv(const std::string& path);

}  // namespace sim
