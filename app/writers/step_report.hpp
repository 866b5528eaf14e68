// A step's report as forces.csv's columns and run.json's summary, both expanded from the one
// field list (sim/step_report.hpp SOFTCONTACT_STEP_FIELDS), as the Python module's dict is.
#pragma once
#include <nlohmann/json.hpp>
#include <string>

#include "sim/step_report.hpp"

namespace app {

std::string step_csv_columns();                                 // "n_colliding,n_border,…", list order
void append_step_csv(std::string& row, const sim::StepReport& r);  // ",v,v,…", list order
nlohmann::json step_summary_json(const sim::StepSummary& s);   // {field: its run summary}

}  // namespace app
