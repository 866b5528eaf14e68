// The study's reports (study.csv, study.md, accuracy_vs_time.png) from its scored rows: one
// row a configuration, the reference first. Shared by the one-machine study and --collect.
#pragma once
#include <cmath>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include "app/study_plan.hpp"
#include "app/study_result.hpp"

namespace app {

struct Row {
  std::string knob, value;
  bool baseline = false, reference = false;
  RunData d;  // its scalars (the arrays are dropped once scored)
  double force_err = NAN, disp_err = NAN, jump = 0;
  bool pareto = false;
  // Mean wall time per simulated millisecond: what a configuration costs to run (the median step
  // says little when bodies sleep between contacts), comparable across time steps.
  double cost() const { return d.dt > 0 ? d.ms_mean * 1e-3 / d.dt : d.ms_mean; }
  double error(bool displacement) const { return d.failed.empty() ? (displacement ? disp_err : force_err) : NAN; }
};

// What the reports say besides the rows: where they were measured and what is missing.
struct ReportInfo {
  std::set<std::string> machines, dates;
  double first_cost = NAN, repeat_cost = NAN;  // the scene's settings, first and again
  std::vector<std::string> missing;            // jobs without a result ("3 (dt 0.5)")
  bool by_disp = false;
  size_t region = 0;
  double interval = 0;
};

std::string csv_text(const std::vector<Row>& rows);  // study.csv
// Marks the Pareto front over the rows, then writes study.csv, study.md and (images) the plot.
void write_reports(const StudyPlan& plan, std::vector<Row>& rows, const ReportInfo& info,
                   const std::filesystem::path& out, bool images, const std::string& backend);

}  // namespace app
