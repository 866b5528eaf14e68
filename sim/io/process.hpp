// Child processes of the external tools (ffmpeg for video, tetgen for meshing): found on PATH,
// run with their output to a log file.
#pragma once
#include <stdexcept>
#include <string>
#include <vector>

namespace sim {

// A child process stopped because the caller was interrupted (a signal the application caught).
struct Interrupted : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The application's "was I asked to stop?" (its signal flag), polled while a child runs; null:
// never. A child of an interrupted run is stopped and run_process throws Interrupted.
void set_process_cancel(bool (*cancelled)());

// The first executable `exe` on PATH (/usr/bin:/bin when unset), or "" when there is none.
std::string find_on_path(const std::string& exe);

// Starts argv (argv[0] a path) in `dir` with stdin from in_fd and stdout and stderr to out_fd; does
// not wait. It runs in a process group of its own (its pid) with SIGKILL as its parent-death
// signal, which Linux sends when the *thread* that started it ends: start it on the thread that
// waits for it. Returns its pid, or -1 when it could not fork (a failed exec exits 127).
int start_process(const std::vector<std::string>& argv, const std::string& dir, int in_fd, int out_fd);

// Runs argv (argv[0] a path) in `dir` with stdin from /dev/null and stdout and stderr into
// `log`; waits. Returns its exit status, 128 + the signal when killed, -1 when it did not start.
// The child dies with its parent (start_process), and when the cancel check fires it gets SIGTERM, SIGKILL a second later,
// and Interrupted is thrown once it is gone.
int run_process(const std::vector<std::string>& argv, const std::string& dir, const std::string& log);

}  // namespace sim
