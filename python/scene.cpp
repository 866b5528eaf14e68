#include "python/scene.hpp"

namespace softcontact_py {

std::shared_ptr<const sim::Scene> reload(const PyScene& s, const std::vector<std::string>& extra) {
  std::vector<std::string> sets = s.overrides;
  sets.insert(sets.end(), extra.begin(), extra.end());
  if (!s.path.empty()) return std::make_shared<const sim::Scene>(sim::load_scene(s.path, sets));
  return std::make_shared<const sim::Scene>(sim::parse_scene_text(s.text, s.name_for_errors, sets));
}

}  // namespace softcontact_py
