#include "study_plan.hpp"
#include "app/scene_load.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

#include "app/run_support.hpp"
#include "report.hpp"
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

StudyPlan read_plan(const std::string& dir) {
  const std::string file = (fs::path(dir) / "plan.json").string();
  if (!fs::exists(file))
    throw sim::InputError(file +
                          ": no study plan here (expected the folder `softcontact study SCENE --plan DIR` wrote)");
  StudyPlan p;
  try {
    const json j = json::parse(sim::read_text_file(file));
    if (!j.is_object() || j.value("format", "") != kFormat || j.value("version", 0) != kVersion)
      throw std::runtime_error("not a softcontact study plan of version " + std::to_string(kVersion));
    p.scene = j.at("scene").get<std::string>();
    p.scene_as_given = j.at("scene_as_given").get<std::string>();
    p.scene_hash = j.at("scene_hash").get<std::string>();
    p.base_sets = j.at("sets").get<std::vector<std::string>>();
    for (const json& k : j.at("knobs"))
      p.knobs.push_back({k.at("name").get<std::string>(), k.at("what").get<std::string>(),
                         k.at("values").get<std::vector<std::string>>(), k.at("scene_value").get<std::string>()});
    p.ref_desc = j.at("reference").get<std::string>();
    p.error = j.at("error").get<std::string>();
    p.sample_t = j.at("samples_s").get<std::vector<double>>();
    for (const json& jb : j.at("jobs"))
      p.jobs.push_back({jb.at("what").get<std::string>(), jb.at("sets").get<std::vector<std::string>>(),
                        jb.at("fields").get<bool>()});
    const int n = static_cast<int>(p.jobs.size());
    for (const json& r : j.at("rows")) {
      p.rows.push_back({r.at("knob").get<std::string>(), r.at("value").get<std::string>(),
                        r.at("scene_value").get<bool>(), r.at("job").get<int>() - 1});
      if (p.rows.back().job < 0 || p.rows.back().job >= n) throw std::runtime_error("a row names a job out of range");
    }
    p.repeat = j.at("repeat_job").is_null() ? -1 : j.at("repeat_job").get<int>() - 1;
    if (n == 0 || p.repeat >= n || p.repeat < -1) throw std::runtime_error("a job list that does not fit its rows");
    p.name = j.at("name").get<std::string>();
    p.force_of = j.at("force_of").get<std::string>();
    p.duration = j.at("duration_s").get<double>();
  } catch (const sim::InputError&) { throw; } catch (const std::exception& e) {
    throw sim::InputError(file + ": not a study plan this version can read (" + e.what() + ")");
  }
  return p;
}

sim::Scene job_scene(const StudyPlan& p, int k) { return sim::load_scene(p.scene, with(p.base_sets, p.jobs[k].sets)); }

}  // namespace app
