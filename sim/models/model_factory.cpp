#include "sim/models/model_factory.hpp"

#include "sim/models/corotational_fem.hpp"
#include "sim/models/xpbd.hpp"

namespace sim {

std::unique_ptr<DeformableModel> make_model(const std::string& kind, const TetMesh& rest, const RestData& rd,
                                            const Material& mat, const SolverOptions& opt) {
  if (kind == "corotational") return std::make_unique<CorotationalFEM>(rest, rd, mat, opt);
  if (kind == "xpbd") return make_xpbd(rest, rd, mat, opt);
  throw InputError("model: expected 'corotational' or 'xpbd', found '" + kind + "'");
}

}  // namespace sim
