// What the World's integration keeps of one step, indexed by body (sim/world_integrate.cpp).
#pragma once
#include <exception>
#include <vector>

#include "sim/base/types.hpp"
#include "sim/models/deformable.hpp"

namespace sim {

struct BodyStepResult {
  bool stepped = false;
  int iterations = 0;
  double residual = 0;
  PhaseTimes ms;
};

struct IntegrationState {
  std::vector<BodyStepResult> results;
  std::vector<std::exception_ptr> errors;  // a body's step that threw, re-thrown in body order
  MatX3 next_load;                         // a target's next attachment load, while it is summed
};

}  // namespace sim
