// Basic numeric types shared by all of sim/: flat row-major Eigen arrays (one vertex per row).
// Contract: V is #V×3 double (metres), T is #T×4 int (vertex indices), F is #F×3 int.
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <chrono>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace sim {

using Vec3 = Eigen::Vector3d;
using Vec4 = Eigen::Vector4d;
using Mat3 = Eigen::Matrix3d;
using MatX3 = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
using MatX3i = Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>;
using MatX4i = Eigen::Matrix<int, Eigen::Dynamic, 4, Eigen::RowMajor>;

// Bad user input (mesh file, scene file, parameter). what() is one line:
// "<file>:<line or JSON pointer>: <what was expected>".
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

inline Vec3 row3(const MatX3& M, int i) { return M.row(i).transpose(); }

// The largest coordinate magnitude (m) any input may give: mesh files, probe keys, probe paths.
constexpr double kMaxCoordinate = 1e9;

// Wall time in milliseconds from a to b (b: now by default), steady clock: the stage, phase,
// render and encode times.
using Clock = std::chrono::steady_clock;
inline double ms_between(Clock::time_point a, Clock::time_point b = Clock::now()) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

// FNV-1a over n bytes, continuing from `h` (start with kFnvOffset): state hashes, run signatures.
constexpr uint64_t kFnvOffset = 1469598103934665603ull;
inline uint64_t fnv1a(const void* p, size_t n, uint64_t h = kFnvOffset) {
  const unsigned char* c = static_cast<const unsigned char*>(p);
  for (size_t i = 0; i < n; ++i) {
    h ^= c[i];
    h *= 1099511628211ull;
  }
  return h;
}

}  // namespace sim
