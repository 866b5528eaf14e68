#pragma once
#include <unistd.h>
#include <filesystem>
#include <fstream>
#include <string>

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
}  // namespace testutil
