#include "app/writers/step_report.hpp"

#include <cstdio>

namespace app {

namespace {
void put(std::string& row, int v) { row += "," + std::to_string(v); }
void put(std::string& row, bool v) { row += v ? ",1" : ",0"; }
void put(std::string& row, double v) {
  char s[32];
  std::snprintf(s, sizeof s, ",%.9g", v);
  row += s;
}
// A summary in the field's own type: counts stay integers in run.json.
nlohmann::json as(double v, int) { return static_cast<long long>(v); }
nlohmann::json as(double v, bool) { return static_cast<long long>(v); }
nlohmann::json as(double v, double) { return v; }
}  // namespace

std::string step_csv_columns() {
  std::string h;
  for (const char* name : sim::kStepFieldNames) h += (h.empty() ? "" : ",") + std::string(name);
  return h;
}

void append_step_csv(std::string& row, const sim::StepReport& r) {
#define SOFTCONTACT_CSV_PUT(type, name, summary, doc) put(row, r.name);
  SOFTCONTACT_STEP_FIELDS(SOFTCONTACT_CSV_PUT)
#undef SOFTCONTACT_CSV_PUT
}

nlohmann::json step_summary_json(const sim::StepSummary& s) {
  nlohmann::json j = nlohmann::json::object();
#define SOFTCONTACT_JSON_PUT(type, name, summary, doc) j[#name] = as(s.name, type{});
  SOFTCONTACT_STEP_FIELDS(SOFTCONTACT_JSON_PUT)
#undef SOFTCONTACT_JSON_PUT
  return j;
}

}  // namespace app
