// Each step's wall time against its real-time deadline (Δt): step_times.csv's rows and run.json's
// "step_ms" distribution. Wall times vary run to run, so they sit apart from forces.csv, whose
// bytes a run repeats.
#pragma once
#include <nlohmann/json.hpp>
#include <string>

#include "app/analysis/metrics.hpp"
#include "sim/step_report.hpp"

namespace app {

// "step,t,wall_ms,detect_ms,…,integrate_ms,solver_iterations,late,behind_ms\n"
std::string step_times_header();
// One row: behind_ms is how far the step ended after it was due (--realtime; else 0).
void append_step_times(std::string& csv, const sim::StepReport& r, double deadline_ms, double behind_ms);
// {p50, p90, p99, p999, max, mean, steps, over_deadline, deadline_ms, realtime_factor}
nlohmann::json step_ms_json(const analysis::StepTimeStats& s);

}  // namespace app
