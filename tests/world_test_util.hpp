// Bodies and measures shared by the World tests.
#pragma once
#include "sim/mesh/mesher.hpp"
#include "sim/world.hpp"

namespace sim::test {

inline BodyConfig sphere_body(const std::string& name, double r, double h, const Vec3& at) {
  BodyConfig b;
  b.name = name;
  b.mesh = mesh_shape(ShapeSpec{"sphere", Vec3(r, 0, 0), h});
  b.mesh.V.rowwise() += at.transpose();
  b.material.young_modulus = 5e3;
  return b;
}
inline Vec3 momentum(const World& w) {
  Vec3 p = Vec3::Zero();
  for (auto& b : w.bodies())
    for (int i = 0; i < b->num_vertices(); ++i) p += b->rest.mass[i] * row3(b->state.v, i);
  return p;
}

}  // namespace sim::test
