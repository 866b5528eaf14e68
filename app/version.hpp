// What built this binary: the project version from CMake and, when built from a git checkout,
// the commit (generated at build time by cmake/version.cmake).
#pragma once
#include <string>

namespace app {
std::string version();       // "0.1.0"
std::string commit();        // "3f2a9c1e0b7d", "…-dirty", or empty outside a checkout
std::string version_line();  // "softcontact 0.1.0 (commit 3f2a9c1e0b7d)"
}  // namespace app
