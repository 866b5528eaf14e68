// Whole-file reads with one-line errors (missing file, directory, unreadable, too large): scene,
// mesh and path files. Invariant: nothing but an InputError for any bad path.
#pragma once
#include <string>

#include "sim/base/types.hpp"  // InputError

namespace sim {

// Text: a NUL byte is refused ("expected a text file").
std::string read_text_file(const std::string& path, size_t max_bytes = size_t(1) << 31);
// The same checks, binary content allowed.
std::string read_binary_file(const std::string& path, size_t max_bytes = size_t(1) << 31);
// Refuses a NUL byte in `bytes` read from `path` as read_text_file does.
void expect_text(const std::string& bytes, const std::string& path);
// The path's extension in lower case, with its dot (".stl"), or "" when it has none.
std::string lower_extension(const std::string& path);

}  // namespace sim
