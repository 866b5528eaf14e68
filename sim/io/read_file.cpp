#include "sim/io/read_file.hpp"

#include <cctype>
#include <filesystem>
#include <fstream>

#include "sim/base/types.hpp"

namespace sim {

void expect_text(const std::string& bytes, const std::string& path) {
  if (bytes.find('\0') != std::string::npos) throw InputError(path + ":1: expected a text file, found binary data");
}

std::string read_text_file(const std::string& path, size_t max_bytes) {
  std::string s = read_binary_file(path, max_bytes);
  expect_text(s, path);
  return s;
}

std::string lower_extension(const std::string& path) {
  std::string e = std::filesystem::path(path).extension().string();
  for (auto& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

std::string read_binary_file(const std::string& path, size_t max_bytes) {
  std::error_code ec;
  auto st = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(st)) throw InputError(path + ": expected an existing file, found none");
  if (std::filesystem::is_directory(st)) throw InputError(path + ": expected a file, found a directory");
  // A FIFO, socket or device would block the read (or never end): only regular files are read.
  if (!std::filesystem::is_regular_file(st)) {
    const char* kind = std::filesystem::is_fifo(st)     ? "a named pipe (FIFO)"
                       : std::filesystem::is_socket(st) ? "a socket"
                       : std::filesystem::is_character_file(st) || std::filesystem::is_block_file(st)
                           ? "a device"
                           : "a special file";
    throw InputError(path + ": expected a regular file, found " + kind);
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": expected a readable file");
  in.seekg(0, std::ios::end);
  auto size = static_cast<long long>(in.tellg());
  if (size < 0) throw InputError(path + ": expected a regular, readable file");
  if (static_cast<size_t>(size) > max_bytes)
    throw InputError(path + ": expected a file of at most " + std::to_string(max_bytes) + " bytes");
  in.seekg(0);
  std::string s(static_cast<size_t>(size), '\0');
  in.read(s.data(), size);
  if (!in) throw InputError(path + ": expected a readable file (read failed)");
  return s;
}

}  // namespace sim
