// Running the CLI from tests: exit code and captured stderr of one command line.
#pragma once
#include <sys/wait.h>

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#ifndef SOFTCONTACT_CLI
#define SOFTCONTACT_CLI "softcontact"
#endif

struct CliResult {
  int code = -1;
  std::string err, out;
};

inline std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// Runs `ENV softcontact ARGS` (ENV: "VAR=value " assignments or empty) with stdout/stderr
// captured into files beside `tag`.
inline CliResult cli_env(const std::string& env, const std::string& args, const std::string& tag) {
  const std::string out = tag + ".stdout", err = tag + ".stderr";
  const std::string cmd = env + "'" + SOFTCONTACT_CLI + "' " + args + " >'" + out + "' 2>'" + err + "' </dev/null";
  const int st = std::system(cmd.c_str());
  CliResult r;
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

inline CliResult cli(const std::string& args, const std::string& tag) { return cli_env("", args, tag); }

// An empty path TempDir()/suite/name (removed if present, its parent made): each test file has a
// suite folder of its own, so names cannot collide between tests that ctest runs in parallel.
inline std::string fresh_dir(const std::string& suite, const std::string& name) {
  const std::filesystem::path d = std::filesystem::path(testing::TempDir()) / suite / name;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d.parent_path());
  return d.string();
}
