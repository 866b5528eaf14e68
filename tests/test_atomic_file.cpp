// sim/atomic_file.hpp: a write gives the whole new file or leaves the old one; no temporary is left
// behind; errors name the path.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include "sim/io/atomic_file.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;

namespace {
std::string read(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}
std::vector<std::string> names_in(const fs::path& d) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(d)) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}
}  // namespace

TEST(AtomicFile, WritesNewAndReplacesOldFilesLeavingNoTemporary) {
  const fs::path d = testutil::temp_dir("atomic_file");
  const fs::path p = d / "out.bin";
  fs::remove(p);
  std::string big(3 << 20, '\0');  // larger than one write() may take
  for (size_t i = 0; i < big.size(); ++i) big[i] = static_cast<char>(i * 131 + 7);
  sim::write_file_atomic(p.string(), big);
  EXPECT_EQ(read(p), big);
  sim::write_file_atomic(p.string(), "second");  // over an existing file
  EXPECT_EQ(read(p), "second");
  sim::write_file_atomic(p.string(), "");
  EXPECT_EQ(fs::file_size(p), 0u);
  EXPECT_EQ(names_in(d), std::vector<std::string>{"out.bin"});
  // A relative path (no folder part) writes into the working directory.
  const fs::path cwd = fs::current_path();
  fs::current_path(d);
  sim::write_file_atomic("rel.txt", "here");
  fs::current_path(cwd);
  EXPECT_EQ(read(d / "rel.txt"), "here");
  EXPECT_EQ(names_in(d), (std::vector<std::string>{"out.bin", "rel.txt"}));
  fs::remove_all(d);
}

TEST(AtomicFile, AMissingFolderOrAFolderInTheWayThrowsNamingThePathAndKeepsTheOldFile) {
  const fs::path d = testutil::temp_dir("atomic_file_err");
  const std::string missing = (d / "no_such_folder" / "x.txt").string();
  try {
    sim::write_file_atomic(missing, "x");
    ADD_FAILURE() << "no error for a missing folder";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(missing), std::string::npos) << e.what();
  }
  // The target is a folder: the write fails, and the folder (with its file) is untouched.
  const fs::path target = d / "is_a_folder";
  fs::create_directories(target);
  testutil::write(target / "keep.txt", "kept");
  EXPECT_THROW(sim::write_file_atomic(target.string(), "x"), std::runtime_error);
  EXPECT_TRUE(fs::is_directory(target));
  EXPECT_EQ(read(target / "keep.txt"), "kept");
  EXPECT_EQ(names_in(d), std::vector<std::string>{"is_a_folder"});
  fs::remove_all(d);
}
