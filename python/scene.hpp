// softcontact.Scene: a validated scene and where it came from (a file or a dict, and the
// overrides), so run() can load it again with the CLI's own extra settings.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "sim/io/scene.hpp"

namespace softcontact_py {

struct PyScene {
  std::string path;                    // the scene file, or empty for a dict
  std::string text;                    // a dict's JSON text (path empty)
  std::string name_for_errors;         // what errors call a dict scene
  std::vector<std::string> overrides;  // POINTER=VALUE, as --set takes them
  std::shared_ptr<const sim::Scene> scene;
};

// Loads the scene from its source with `overrides` and then `extra` (throws sim::InputError).
std::shared_ptr<const sim::Scene> reload(const PyScene& s, const std::vector<std::string>& extra = {});

}  // namespace softcontact_py
