// Child processes of the external tools (ffmpeg for video, tetgen for meshing): found on PATH,
// run with their output to a log file.
#pragma once
#include <string>
#include <vector>

namespace sim {

// The first executable `exe` on PATH (/usr/bin:/bin when unset), or "" when there is none.
std::string find_on_path(const std::string& exe);

// Runs argv (argv[0] a path) in `dir` with stdin from /dev/null and stdout and stderr into
// `log`; waits. Returns its exit status, 128 + the signal when killed, -1 when it did not start.
int run_process(const std::vector<std::string>& argv, const std::string& dir, const std::string& log);

}  // namespace sim
