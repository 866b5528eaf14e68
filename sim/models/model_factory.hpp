// The deformable models by name, as a scene names them.
#pragma once
#include <memory>
#include <string>

#include "sim/models/deformable.hpp"

namespace sim {

// "corotational" (implicit co-rotational linear FEM) or "xpbd" (XPBD edge + volume constraints).
std::unique_ptr<DeformableModel> make_model(const std::string& kind, const TetMesh& rest, const RestData& rd,
                                            const Material& mat, const SolverOptions& opt);

}  // namespace sim
