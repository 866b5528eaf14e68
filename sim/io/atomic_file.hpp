// Atomic output files: an unnamed O_TMPFILE in the target folder linked in when complete (or,
// where unsupported, "<path>.tmp.<pid>" renamed over <path>); no fsync: safe against kills, not power loss.
// In: path, bytes. Out: either the complete new file at <path> or the old one untouched.
// Errors (unwritable folder, full disk) throw std::runtime_error naming the path.
#pragma once
#include <string>
#include <string_view>

namespace sim {
void write_file_atomic(const std::string& path, std::string_view bytes);
}
