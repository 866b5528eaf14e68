#include "study_plan.hpp"
#include "app/scene_load.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

#include "app/run_support.hpp"
#include "report.hpp"
#include "sim/io/json_reader.hpp"
#include "sim/io/read_file.hpp"
#include "study_knobs.hpp"

namespace app {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {
constexpr const char* kFormat = "softcontact-study-plan";
constexpr int kVersion = 1;

std::vector<std::string> with(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}
}  // namespace

std::string scene_hash(const std::string& bytes, const std::string& path) {
  const std::string doc = sim::scene_document(bytes, path).dump();
  return hex64(sim::fnv1a(doc.data(), doc.size()));
}

namespace {
// The knobs the plan sweeps: --values replacing a knob's values, --knobs choosing some (all
// by default); `all` keeps every knob of the scene (the reference takes the finest of each).
std::vector<Knob> chosen_knobs(const StudyOptions& opt, std::vector<Knob>& all) {
  std::vector<Knob> knobs;
  for (const auto& value : opt.values) {
    const std::string& name = value.first;  // not a structured binding: clang 14 cannot capture one
    const auto& vals = value.second;
    auto it = std::find_if(all.begin(), all.end(), [&](const Knob& k) { return k.name == name; });
    if (it == all.end()) throw sim::InputError("--values " + name + ": not a knob of this scene");
    if (!opt.knobs.empty() && std::find(opt.knobs.begin(), opt.knobs.end(), name) == opt.knobs.end())
      throw sim::InputError("--values " + name + ": expected a knob of --knobs (add it there, or drop --values " +
                            name + ")");
    if (vals.empty()) throw sim::InputError("--values " + name + ": expected at least one value");
    it->values = vals;
  }
  if (opt.knobs.empty()) {
    knobs = all;
  } else {
    for (const auto& n : opt.knobs) {
      auto it = std::find_if(all.begin(), all.end(), [&](const Knob& k) { return k.name == n; });
      if (it == all.end()) {
        std::string known;
        for (const auto& k : all) known += (known.empty() ? "" : ", ") + k.name;
        throw sim::InputError("--knobs: '" + n + "' is not a knob of this scene (expected one of: " + known + ")");
      }
      knobs.push_back(*it);
    }
  }
  return knobs;
}
}  // namespace

StudyPlan make_plan(const StudyOptions& opt, std::vector<sim::Scene>* scenes) {
  StudyPlan p;
  std::error_code ec;
  const fs::path abs = fs::absolute(opt.scene, ec);
  p.scene = ec ? opt.scene : abs.lexically_normal().string();
  p.scene_as_given = opt.scene;
  p.base_sets = opt.sets;
  if (opt.duration > 0) p.base_sets.push_back("/simulation/duration=" + num(opt.duration));
  // Loaded here by the name the user gave (errors name it so); the jobs load the absolute path.
  // One read: the bytes parsed are the bytes hashed.
  const std::string bytes = sim::read_text_file(opt.scene, size_t(64) << 20);
  const sim::Scene base = sim::parse_scene_text(bytes, opt.scene, p.base_sets);
  print_warnings(base);
  p.scene_hash = scene_hash(bytes, opt.scene);
  if (opt.error != "force" && opt.error != "displacement")
    throw sim::InputError("--error: expected force or displacement, found '" + opt.error + "'");
  p.error = opt.error;
  std::vector<Knob> all = make_knobs(base);
  std::vector<Knob> knobs = chosen_knobs(opt, all);
  finish_knobs(all);
  finish_knobs(knobs);
  for (const auto& k : knobs) p.knobs.push_back({k.name, k.what, k.values, k.baseline});

  // Every configuration is parsed before anything runs, so a bad value fails in a second.
  std::vector<std::string> ref_sets;
  for (const auto& k : all) {
    ref_sets = with(ref_sets, k.sets(k.finest));
    p.ref_desc += (p.ref_desc.empty() ? "" : ", ") + k.name + " " + k.finest;
  }
  auto add_job = [&](StudyJob j) {
    sim::Scene s = sim::load_scene(opt.scene, with(p.base_sets, j.sets));
    if (scenes) scenes->push_back(std::move(s));
    p.jobs.push_back(std::move(j));
    return static_cast<int>(p.jobs.size()) - 1;
  };
  add_job({"reference", ref_sets, true});
  std::map<std::string, int> job_of;  // override set -> job (the baseline recurs in every series)
  for (const auto& k : knobs)
    for (const auto& v : k.values) {
      const bool baseline = v == k.baseline;
      const auto sets = baseline ? std::vector<std::string>{} : k.sets(v);
      std::string key;
      for (const auto& s : sets) key += s + ";";
      auto it = job_of.find(key);
      const int job = it != job_of.end()
                          ? it->second
                          : job_of[key] = add_job({baseline ? "the scene's settings" : k.name + " " + v, sets, true});
      p.rows.push_back({k.name, v, baseline, job});
    }
  // The scene's own settings once more, last: how far apart two runs of the same work are.
  if (job_of.count("")) p.repeat = add_job({"the scene's settings again", {}, false});

  // Samples for the displacement error: 100 Hz, on multiples of the coarsest time step swept.
  double coarsest = base.world.dt;
  for (const auto& k : knobs)
    if (k.name == "dt")
      for (const auto& v : k.values) coarsest = std::max(coarsest, base.world.dt * parse_number("dt", v));
  const double interval = coarsest * std::max(1.0, std::round(0.01 / coarsest));
  for (double t = interval; t <= base.duration + 1e-9; t += interval) p.sample_t.push_back(t);
  p.name = base.name;
  p.force_of = base.probe ? "probe's feedback force" : "net contact force on " + base.bodies[0].name;
  p.duration = base.duration;
  return p;
}

json StudyPlan::to_json() const {
  json j;
  j["format"] = kFormat;
  j["version"] = kVersion;
  j["scene"] = scene;
  j["scene_as_given"] = scene_as_given;
  j["scene_hash"] = scene_hash;
  j["sets"] = base_sets;
  j["knobs"] = json::array();
  for (const auto& k : knobs)
    j["knobs"].push_back({{"name", k.name}, {"what", k.what}, {"values", k.values}, {"scene_value", k.baseline}});
  j["reference"] = ref_desc;
  j["error"] = error;
  j["samples_s"] = sample_t;
  j["jobs"] = json::array();
  for (size_t i = 0; i < jobs.size(); ++i)
    j["jobs"].push_back({{"job", i + 1}, {"what", jobs[i].what}, {"sets", jobs[i].sets}, {"fields", jobs[i].fields}});
  j["rows"] = json::array();
  for (const auto& r : rows)
    j["rows"].push_back({{"knob", r.knob}, {"value", r.value}, {"scene_value", r.baseline}, {"job", r.job + 1}});
  j["repeat_job"] = repeat >= 0 ? json(repeat + 1) : json(nullptr);
  j["name"] = name;
  j["force_of"] = force_of;
  j["duration_s"] = duration;
  return j;
}

std::string StudyPlan::id() const {
  const std::string s = to_json().dump();
  return hex64(sim::fnv1a(s.data(), s.size()));
}

namespace {
// A field of plan.json, read with the pointer it sits at: a missing key or a wrong type is one
// line naming both (the plan is the tool's own file, so this means it was edited or cut short).
struct PlanReader {
  const std::string& file;
  [[noreturn]] void fail(const std::string& ptr, const std::string& what) const {
    throw sim::InputError(file + ": " + ptr + ": " + what + " (a plan `study --plan` wrote was edited or cut short?)");
  }
  const json& at(const json& o, const std::string& ptr, const char* key) const {
    if (!o.is_object()) fail(ptr, "expected an object, found " + sim::json_type_name(o));
    auto it = o.find(key);
    if (it == o.end()) fail(ptr + "/" + key, "expected a value, found none");
    return *it;
  }
  template <class T>
  T get(const json& o, const std::string& ptr, const char* key, const char* what) const {
    const json& v = at(o, ptr, key);
    try {
      return v.get<T>();
    } catch (const json::exception&) { fail(ptr + "/" + key, std::string("expected ") + what + ", found " + sim::json_type_name(v)); }
  }
  const json& list(const json& o, const std::string& ptr, const char* key) const {
    const json& v = at(o, ptr, key);
    if (!v.is_array()) fail(ptr + "/" + key, "expected a list, found " + sim::json_type_name(v));
    return v;
  }
};
}  // namespace

StudyPlan read_plan(const std::string& dir) {
  const std::string file = (fs::path(dir) / "plan.json").string();
  if (!fs::exists(file))
    throw sim::InputError(file +
                          ": no study plan here (expected the folder `softcontact study SCENE --plan DIR` wrote)");
  const json j = sim::parse_json_text(sim::read_text_file(file), file);  // syntax: file:line:column
  const PlanReader r{file};
  if (!j.is_object() || !j.contains("format") || j["format"] != kFormat)
    throw sim::InputError(file + ": expected a softcontact study plan (\"format\": \"" + kFormat + "\"), found " +
                          (j.is_object() && j.contains("format") ? j["format"].dump() : "no format"));
  if (!j.contains("version") || j["version"] != kVersion)
    throw sim::InputError(file + ": a study plan of version " + (j.contains("version") ? j["version"].dump() : "none") +
                          "; this softcontact reads version " + std::to_string(kVersion) +
                          " (make the plan again with study --plan)");
  StudyPlan p;
  using strings = std::vector<std::string>;
  p.scene = r.get<std::string>(j, "", "scene", "a path");
  p.scene_as_given = r.get<std::string>(j, "", "scene_as_given", "a path");
  p.scene_hash = r.get<std::string>(j, "", "scene_hash", "a hash");
  p.base_sets = r.get<strings>(j, "", "sets", "a list of POINTER=VALUE strings");
  const json& knobs = r.list(j, "", "knobs");
  for (size_t i = 0; i < knobs.size(); ++i) {
    const std::string at = "/knobs/" + std::to_string(i);
    p.knobs.push_back({r.get<std::string>(knobs[i], at, "name", "a knob's name"),
                       r.get<std::string>(knobs[i], at, "what", "a string"),
                       r.get<strings>(knobs[i], at, "values", "a list of strings"),
                       r.get<std::string>(knobs[i], at, "scene_value", "a string")});
  }
  p.ref_desc = r.get<std::string>(j, "", "reference", "a string");
  p.error = r.get<std::string>(j, "", "error", "force or displacement");
  p.sample_t = r.get<std::vector<double>>(j, "", "samples_s", "a list of times (s)");
  const json& jobs = r.list(j, "", "jobs");
  for (size_t i = 0; i < jobs.size(); ++i) {
    const std::string at = "/jobs/" + std::to_string(i);
    p.jobs.push_back({r.get<std::string>(jobs[i], at, "what", "a string"),
                      r.get<strings>(jobs[i], at, "sets", "a list of POINTER=VALUE strings"),
                      r.get<bool>(jobs[i], at, "fields", "true or false")});
  }
  const int n = static_cast<int>(p.jobs.size());
  if (n == 0) r.fail("/jobs", "expected at least one job, found none");
  const json& rows = r.list(j, "", "rows");
  for (size_t i = 0; i < rows.size(); ++i) {
    const std::string at = "/rows/" + std::to_string(i);
    p.rows.push_back({r.get<std::string>(rows[i], at, "knob", "a knob's name"),
                      r.get<std::string>(rows[i], at, "value", "a string"),
                      r.get<bool>(rows[i], at, "scene_value", "true or false"),
                      r.get<int>(rows[i], at, "job", "a job number") - 1});
    if (p.rows.back().job < 0 || p.rows.back().job >= n)
      r.fail(at + "/job", "expected a job in 1 ... " + std::to_string(n) + ", found " + std::to_string(p.rows.back().job + 1));
  }
  const json& rep = r.at(j, "", "repeat_job");
  p.repeat = rep.is_null() ? -1 : r.get<int>(j, "", "repeat_job", "a job number or null") - 1;
  if (p.repeat >= n || p.repeat < -1)
    r.fail("/repeat_job", "expected a job in 1 ... " + std::to_string(n) + " or null, found " + rep.dump());
  p.name = r.get<std::string>(j, "", "name", "a string");
  p.force_of = r.get<std::string>(j, "", "force_of", "a string");
  p.duration = r.get<double>(j, "", "duration_s", "a duration (s)");
  return p;
}

sim::Scene job_scene(const StudyPlan& p, int k, const std::string& plan_file) {
  const std::vector<std::string> sets = with(p.base_sets, p.jobs[k].sets);
  try {
    return sim::load_scene(p.scene, sets);
  } catch (const sim::InputError& e) {
    // The scene matches its hash (the caller checked), so a refused value came from the plan: name
    // the plan's setting whose pointer the message names, else the job's settings.
    const std::string msg = e.what(), prefix = p.scene + ": ";
    std::string where = "/jobs/" + std::to_string(k) + "/sets";
    if (msg.rfind(prefix, 0) == 0) {
      const std::string ptr = msg.substr(prefix.size(), msg.find(": ", prefix.size()) - prefix.size());
      for (size_t i = 0; i < sets.size(); ++i) {
        const std::string key = sets[i].substr(0, sets[i].find('='));
        if (!key.empty() && (ptr == key || ptr.rfind(key + "/", 0) == 0))
          where = i < p.base_sets.size() ? "/sets/" + std::to_string(i)
                                         : "/jobs/" + std::to_string(k) + "/sets/" + std::to_string(i - p.base_sets.size());
      }
    }
    throw sim::InputError(plan_file + ": " + where + ": the scene refuses this plan's setting (was the plan edited?): " +
                          msg);
  }
}

}  // namespace app
