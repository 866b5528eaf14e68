#pragma once
#include <unistd.h>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

#include "sim/base/types.hpp"  // InputError

namespace testutil {
inline std::filesystem::path temp_dir(const std::string& name) {
  auto d = std::filesystem::temp_directory_path() / ("softcontact_test_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::create_directories(d);
  return d;
}
inline std::string write(const std::filesystem::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
  return p.string();
}
// The message of the InputError f throws, or "(no error)".
inline std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const sim::InputError& e) { return e.what(); }
  return "(no error)";
}
}  // namespace testutil
