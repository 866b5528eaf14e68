// A study as independent jobs: the reference (the finest setting of every knob), one job per
// distinct configuration the rows ask for, and the scene's own settings once more (the noise
// line); the rows that read them. `study --plan DIR` writes it as DIR/plan.json and DIR/jobs.txt,
// `--job K` runs line K, `--collect` reads the results; the one-machine study runs the same plan
// in process.
#pragma once
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sim/io/scene.hpp"
#include "study.hpp"

namespace app {

struct StudyJob {
  std::string what;               // "reference", "dt 0.5", "the scene's settings"
  std::vector<std::string> sets;  // overrides after the plan's base_sets
  bool fields = true;             // record the displacement fields (the repeat run does not need them)
};

struct StudyRow {
  std::string knob, value;
  bool baseline = false;  // the scene's own value of the knob
  int job = 0;            // index into jobs
};

struct StudyPlan {
  std::string scene;           // absolute path of the scene file
  std::string scene_as_given;  // as the user typed it (for study.md)
  std::string scene_hash;      // FNV-1a of the scene file's bytes: a job refuses an edited scene
  std::vector<std::string> base_sets;
  struct KnobInfo {
    std::string name, what;
    std::vector<std::string> values;
    std::string baseline;
  };
  std::vector<KnobInfo> knobs;  // swept, in order
  std::string ref_desc;         // "resolution 0.75, dt 0.5, …"
  std::string error = "force";  // force | displacement: the error of the Pareto front and the plot
  std::vector<double> sample_t;
  std::vector<StudyJob> jobs;  // jobs[0] is the reference
  std::vector<StudyRow> rows;
  int repeat = -1;  // the job that runs the scene's settings again, or -1
  // From the base scene, for the report.
  std::string name, force_of;
  double duration = 0;

  nlohmann::json to_json() const;
  std::string id() const;  // FNV-1a of to_json(): stamps the results
};

// The plan of `opt`, every configuration's scene parsed (and meshed) once to validate it; the
// parsed scenes per job in `scenes` when asked for. Throws sim::InputError on bad options.
StudyPlan make_plan(const StudyOptions& opt, std::vector<sim::Scene>* scenes = nullptr);
// A plan read back from DIR/plan.json; throws sim::InputError naming the file when it is not one.
StudyPlan read_plan(const std::string& dir);
// The scene of job k (parsed, meshed). A setting the scene refuses is blamed on the plan's file,
// at the pointer of that setting (the caller has checked that the scene is the plan's).
sim::Scene job_scene(const StudyPlan& p, int k, const std::string& plan_file);
// FNV-1a of the scene's document (its JSON with what it extends, sim::scene_document), hex: a
// job refuses a plan whose scene or base scene changed since.
std::string scene_hash(const std::string& bytes, const std::string& path);

}  // namespace app
