#include "sim/step_report.hpp"

#include <algorithm>

namespace sim {

StageTimes& StageTimes::operator+=(const StageTimes& o) {
#define SOFTCONTACT_TIME_ADD(name) name += o.name;
  SOFTCONTACT_STAGE_TIMES(SOFTCONTACT_TIME_ADD)
#undef SOFTCONTACT_TIME_ADD
  model += o.model;
  return *this;
}

namespace {
enum Summary { Max, Sum, Last };
void fold(double& acc, double v, Summary s) {
  if (s == Max) acc = std::max(acc, v);
  else if (s == Sum) acc += v;
  else acc = v;
}
}  // namespace

void StepSummary::add(const StepReport& r) {
#define SOFTCONTACT_SUMMARY_ADD(type, name, summary, doc) fold(name, static_cast<double>(r.name), summary);
  SOFTCONTACT_STEP_FIELDS(SOFTCONTACT_SUMMARY_ADD)
#undef SOFTCONTACT_SUMMARY_ADD
}

}  // namespace sim
