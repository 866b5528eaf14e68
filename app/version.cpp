#include "version.hpp"

#include "softcontact_version.hpp"

namespace app {
std::string version() { return SOFTCONTACT_VERSION; }
std::string commit() { return SOFTCONTACT_COMMIT; }
std::string version_line() {
  const std::string c = commit();
  return "softcontact " + version() + (c.empty() ? " (not built from a git checkout)" : " (commit " + c + ")");
}
}  // namespace app
