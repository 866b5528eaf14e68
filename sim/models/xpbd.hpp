// XPBD tetrahedral model (Macklin et al. 2016): edge-length and tet-volume constraints.
// The cheap model of the accuracy/time study. Edge stiffness k_e = E·V_e/L0² (V_e: a sixth of
// the incident tets' volume), volume compliance V0/K with K = E/(3(1−2ν)); energy ½ΣC²/α.
#pragma once
#include "sim/models/deformable.hpp"

namespace sim {
std::unique_ptr<DeformableModel> make_xpbd(const TetMesh& rest, const RestData& rd, const Material& mat,
                                           const SolverOptions& opt);
}
