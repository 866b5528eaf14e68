// The text mesh readers' shared pieces: a line-counting tokenizer whose every error is one line
// "<file>:<line>: expected …", index and tag checks, and the flat arrays → TetMesh step.
#pragma once
#include <charconv>
#include <cmath>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "sim/mesh/mesh.hpp"

namespace sim::mesh_io {

// Whitespace tokenizer that tracks line numbers. `comment` starts a comment to end of line.
class Tokens {
 public:
  Tokens(const std::string& text, std::string name, char comment = 0)
      : s_(text), name_(std::move(name)), comment_(comment) {}

  [[noreturn]] void fail(std::string what) const {
    for (auto& c : what)  // bytes of a binary file would garble the one-line message
      if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f) c = '?';
    throw InputError(name_ + ":" + std::to_string(line_) + ": expected " + what);
  }
  bool at_end() {
    skip();
    return pos_ >= s_.size();
  }
  int line() const { return line_; }
  // Next token on any line.
  std::string_view next(const char* what) {
    skip();
    if (pos_ >= s_.size()) fail(std::string(what) + ", found end of file");
    size_t b = pos_;
    // (comment_ == 0 means no comment character: a NUL byte is then part of a token, not an
    // empty token forever.)
    while (pos_ < s_.size() && !isspace_(s_[pos_]) && (comment_ == 0 || s_[pos_] != comment_)) ++pos_;
    return std::string_view(s_).substr(b, pos_ - b);
  }
  // True when the rest of the current line holds no token.
  bool line_done() {
    while (pos_ < s_.size() && s_[pos_] != '\n' && isspace_(s_[pos_])) ++pos_;
    return pos_ >= s_.size() || s_[pos_] == '\n' || (comment_ && s_[pos_] == comment_);
  }
  void skip_line() {
    while (pos_ < s_.size() && s_[pos_] != '\n') ++pos_;
  }
  long long integer(const char* what) {
    auto t = next(what);
    long long v = 0;
    auto r = std::from_chars(t.data(), t.data() + t.size(), v);
    if (r.ec != std::errc() || r.ptr != t.data() + t.size())
      fail(std::string(what) + " (an integer), found '" + std::string(t.substr(0, 32)) + "'");
    return v;
  }
  double real(const char* what) {
    auto t = next(what);
    double v = 0;
    auto r = std::from_chars(t.data(), t.data() + t.size(), v);
    if (r.ec != std::errc() || r.ptr != t.data() + t.size())
      fail(std::string(what) + " (a number), found '" + std::string(t.substr(0, 32)) + "'");
    if (!std::isfinite(v) || std::abs(v) > kMaxCoordinate)
      fail(std::string(what) + " (a finite number of magnitude <= 1e9), found '" + std::string(t.substr(0, 32)) + "'");
    return v;
  }
  // A count that must fit in the remaining bytes (each item needs >= min_bytes characters).
  long long count(const char* what, long long min_bytes = 2) {
    long long n = integer(what);
    if (n < 0) fail(std::string(what) + " (a non-negative count)");
    if (n > static_cast<long long>(s_.size() - pos_) / min_bytes + 1)
      fail(std::string(what) + " that fits the file size, found " + std::to_string(n));
    return n;
  }
  void expect(std::string_view word) {
    auto t = next(std::string(word).c_str());
    if (t != word) fail("'" + std::string(word) + "', found '" + std::string(t.substr(0, 32)) + "'");
  }
  const std::string& name() const { return name_; }

 private:
  static bool isspace_(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v'; }
  void skip() {
    while (pos_ < s_.size()) {
      char c = s_[pos_];
      if (c == '\n') {
        ++line_;
        ++pos_;
      } else if (isspace_(c)) {
        ++pos_;
      } else if (comment_ && c == comment_) {
        while (pos_ < s_.size() && s_[pos_] != '\n') ++pos_;
      } else {
        break;
      }
    }
  }
  const std::string& s_;
  std::string name_;
  char comment_;
  size_t pos_ = 0;
  int line_ = 1;
};

inline int to_index(long long v, Tokens& tk, long long lo, long long hi, const char* what) {
  if (v < lo || v > hi)
    tk.fail(std::string(what) + " in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], found " +
            std::to_string(v));
  return static_cast<int>(v);
}

// Node tag → index, for files whose tags are not contiguous.
struct TagMap {
  std::unordered_map<long long, int> m;
  int add(long long tag, Tokens& tk) {
    auto [it, ok] = m.emplace(tag, static_cast<int>(m.size()));
    if (!ok) tk.fail("a unique node tag, found duplicate " + std::to_string(tag));
    return it->second;
  }
  int get(long long tag, Tokens& tk) const {
    auto it = m.find(tag);
    if (it == m.end()) tk.fail("a defined node tag, found " + std::to_string(tag));
    return it->second;
  }
};

inline TetMesh build(std::vector<double>& xyz, std::vector<int>& tets) {
  TetMesh m;
  m.V = Eigen::Map<MatX3>(xyz.data(), static_cast<int>(xyz.size() / 3), 3);
  m.T = Eigen::Map<MatX4i>(tets.data(), static_cast<int>(tets.size() / 4), 4);
  return m;
}

}  // namespace sim::mesh_io
