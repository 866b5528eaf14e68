#include "app/writers/step_times.hpp"

#include <cstdio>

namespace app {

std::string step_times_header() {
  std::string h = "step,t,wall_ms";
#define SOFTCONTACT_TIME_COLUMN(name) h += "," #name "_ms";
  SOFTCONTACT_STAGE_TIMES(SOFTCONTACT_TIME_COLUMN)
#undef SOFTCONTACT_TIME_COLUMN
  return h + ",solver_iterations,late,behind_ms\n";
}

void append_step_times(std::string& csv, const sim::StepReport& r, double deadline_ms, double behind_ms) {
  char b[64];
  std::snprintf(b, sizeof b, "%d,%.6f,%.4f", r.step, r.t, r.wall_ms);
  csv += b;
#define SOFTCONTACT_TIME_VALUE(name)                  \
  std::snprintf(b, sizeof b, ",%.4f", r.ms.name); \
  csv += b;
  SOFTCONTACT_STAGE_TIMES(SOFTCONTACT_TIME_VALUE)
#undef SOFTCONTACT_TIME_VALUE
  std::snprintf(b, sizeof b, ",%d,%d,%.4f\n", r.solver_iterations, r.wall_ms > deadline_ms ? 1 : 0, behind_ms);
  csv += b;
}

nlohmann::json step_ms_json(const analysis::StepTimeStats& s) {
  return {{"p50", s.p50},   {"p90", s.p90},
          {"p99", s.p99},   {"p999", s.p999},
          {"max", s.max},   {"mean", s.mean},
          {"steps", s.steps}, {"over_deadline", s.over_deadline},
          {"deadline_ms", s.deadline_ms}, {"realtime_factor", s.realtime_factor}};
}

}  // namespace app
