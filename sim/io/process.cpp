#include "sim/io/process.hpp"

#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <sstream>
#include <thread>

namespace sim {

std::string find_on_path(const std::string& exe) {
  const char* p = std::getenv("PATH");
  std::stringstream ss(p ? p : "/usr/bin:/bin");
  for (std::string dir; std::getline(ss, dir, ':');) {
    const std::string f = (dir.empty() ? "." : dir) + "/" + exe;
    if (access(f.c_str(), X_OK) == 0) return f;
  }
  return {};
}

namespace {
std::atomic<bool (*)()> g_cancelled{nullptr};
bool cancelled() {
  bool (*f)() = g_cancelled.load();
  return f && f();
}
}  // namespace

void set_process_cancel(bool (*f)()) { g_cancelled.store(f); }

int start_process(const std::vector<std::string>& argv, const std::string& dir, int in_fd, int out_fd) {
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const pid_t parent = getpid();
  const pid_t pid = fork();
  if (pid < 0) return -1;
  if (pid == 0) {  // the child: async-signal-safe calls only, up to exec
    setpgid(0, 0);
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(127);  // the parent died before the line above
    signal(SIGINT, SIG_DFL), signal(SIGTERM, SIG_DFL), signal(SIGHUP, SIG_DFL), signal(SIGPIPE, SIG_DFL);
    if (dup2(in_fd, 0) < 0 || dup2(out_fd, 1) < 0 || dup2(out_fd, 2) < 0 || chdir(dir.c_str()) != 0) _exit(127);
    execv(args[0], args.data());
    _exit(127);
  }
  setpgid(pid, pid);  // also from here: no window in which a signal to the group would miss it
  return pid;
}

int run_process(const std::vector<std::string>& argv, const std::string& dir, const std::string& log) {
  const int logfd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  const int nullfd = open("/dev/null", O_RDONLY | O_CLOEXEC);
  if (logfd < 0 || nullfd < 0) {
    if (logfd >= 0) close(logfd);
    if (nullfd >= 0) close(nullfd);
    return -1;
  }
  const pid_t pid = start_process(argv, dir, nullfd, logfd);
  if (pid < 0) {
    close(logfd);
    close(nullfd);
    return -1;
  }
  close(logfd);
  close(nullfd);
  int status = 0;
  bool stopping = false;
  auto since = std::chrono::steady_clock::now();
  for (;;) {
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) break;
    if (r < 0 && errno != EINTR) return -1;
    if (!stopping && cancelled()) {
      kill(-pid, SIGTERM);
      stopping = true;
      since = std::chrono::steady_clock::now();
    } else if (stopping && std::chrono::steady_clock::now() - since > std::chrono::seconds(1)) {
      kill(-pid, SIGKILL);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (stopping) throw Interrupted(std::string(argv[0]) + " stopped: interrupted");
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

}  // namespace sim
