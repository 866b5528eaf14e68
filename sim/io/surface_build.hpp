// The surface readers' shared step: vertices merged on exact coordinates as they are read (STL
// repeats each vertex per facet), triangles collected, the flat arrays → SurfaceMesh.
#pragma once
#include <cstring>
#include <unordered_map>
#include <vector>

#include "sim/io/surface.hpp"

namespace sim {

class SurfaceBuilder {
 public:
  void reserve(size_t triangles) { f_.reserve(3 * triangles); }
  int vertex(const Vec3& p) {
    Key k;
    std::memcpy(k.b, p.data(), sizeof k.b);
    auto [it, added] = index_.emplace(k, static_cast<int>(v_.size() / 3));
    if (added) v_.insert(v_.end(), {p.x(), p.y(), p.z()});
    return it->second;
  }
  int add_vertex(const Vec3& p) {  // indexed formats: every vertex kept, in order
    v_.insert(v_.end(), {p.x(), p.y(), p.z()});
    return static_cast<int>(v_.size() / 3) - 1;
  }
  int vertices() const { return static_cast<int>(v_.size() / 3); }
  void triangle(int a, int b, int c) { f_.insert(f_.end(), {a, b, c}); }
  SurfaceMesh finish(const std::string& name) {
    if (f_.empty()) throw InputError(name + ": expected at least one triangle, found none");
    SurfaceMesh s;
    s.V = Eigen::Map<MatX3>(v_.data(), vertices(), 3);
    s.F = Eigen::Map<MatX3i>(f_.data(), static_cast<int>(f_.size() / 3), 3);
    return s;
  }

 private:
  struct Key {
    uint64_t b[3];
    bool operator==(const Key& o) const { return b[0] == o.b[0] && b[1] == o.b[1] && b[2] == o.b[2]; }
  };
  struct Hash {
    size_t operator()(const Key& k) const { return k.b[0] * 0x9E3779B97F4A7C15ull ^ (k.b[1] * 31 + k.b[2]); }
  };
  std::vector<double> v_;
  std::vector<int> f_;
  std::unordered_map<Key, int, Hash> index_;
};

}  // namespace sim
