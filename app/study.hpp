// `study`: what accuracy costs in time.
// In: a scene, the knobs to sweep (one at a time from the scene's own settings) and a reference
// run at the finest setting of every knob. Out: DIR/study.csv, study.md (Pareto-optimal rows
// marked), accuracy_vs_time.png. The same study past one machine: `--plan DIR` writes its jobs
// (DIR/jobs.txt, one command line each, for GNU parallel or a Slurm array), `--plan DIR --job K`
// runs one into DIR/results/, `--collect DIR` writes the reports from the results.
// Invariants: every file is written atomically; study.csv is rewritten after each configuration,
// so an interrupted study keeps the rows it finished.
#pragma once
#include <map>
#include <string>
#include <vector>

namespace app {

struct StudyOptions {
  std::string scene;  // scene file
  std::string out = "out/study";
  std::vector<std::string> sets;                           // overrides applied to every configuration
  std::vector<std::string> knobs;                          // empty: every knob the scene supports
  std::map<std::string, std::vector<std::string>> values;  // knob -> values (replaces the defaults)
  double duration = 0;                                     // s; 0: the scene's
  std::string error = "force";     // the error of the Pareto front and the plot: force | displacement
  std::string backend = "osmesa";  // for the plot
  bool images = true;              // false: no accuracy_vs_time.png
  bool quiet = false;
  std::string plan;     // non-empty: write the plan into this folder (or, with job, run one of its jobs)
  int job = 0;          // 1-based line of the plan's jobs.txt; 0: none
  std::string collect;  // non-empty: write the reports from this plan folder's results
  bool out_given = false, error_given = false;  // --out / --error typed (collect: OUT defaults to DIR)
};

// Returns the exit code (0 done, 1 failed, interrupted or, collecting, jobs missing). Throws sim::InputError on bad
// options.
int run_study(const StudyOptions& opt);

}  // namespace app
