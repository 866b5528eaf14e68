#include "study_knobs.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "report.hpp"

namespace app {
using nlohmann::json;

double parse_number(const std::string& knob, const std::string& v) {
  const double d = to_number(v);
  if (d > 0) return d;
  throw sim::InputError("--values " + knob + ": expected positive numbers, found '" + v + "'");
}

double to_number(const std::string& v) {
  try {
    size_t used = 0;
    const double d = std::stod(v, &used);
    if (used == v.size() && std::isfinite(d)) return d;
  } catch (const std::exception&) {}
  return std::numeric_limits<double>::quiet_NaN();
}

namespace {

// A knob whose values are numbers in [lo, hi], written to one scene pointer; `expected` names
// them in the error line. `finest` empty: the reference keeps the scene's value.
struct Bounds {
  double lo, hi;
  std::string expected;  // the values in words, for the error line
};
Knob bounded_knob(const std::string& name, const std::string& what, std::vector<std::string> values,
                  std::string baseline, std::string finest, const std::string& pointer, const Bounds& b) {
  const double lo = b.lo, hi = b.hi;
  const std::string& expected = b.expected;
  return {name,
          what,
          std::move(values),
          std::move(baseline),
          std::move(finest),
          [name, pointer, lo, hi, expected](const std::string& v) {
            const double d = to_number(v);
            if (!(d >= lo && d <= hi))
              throw sim::InputError("--values " + name + ": expected " + expected + ", found '" + v + "'");
            return std::vector<std::string>{pointer + "=" + num(d)};
          }};
}

// A knob whose values are names, one of `values`, written to one scene pointer.
Knob choice_knob(const std::string& name, const std::string& what, std::vector<std::string> values,
                 std::string baseline, std::string finest, const std::string& pointer) {
  std::string expected;
  for (const auto& v : values) expected += (expected.empty() ? "" : " or ") + v;
  return {name,
          what,
          values,
          std::move(baseline),
          std::move(finest),
          [name, pointer, values, expected](const std::string& v) {
            if (std::find(values.begin(), values.end(), v) == values.end())
              throw sim::InputError("--values " + name + ": expected " + expected + ", found '" + v + "'");
            return std::vector<std::string>{pointer + "=" + v};
          }};
}

// A response parameter in [0, 1] (λ, μ, θ) swept at the scene pointer given; the reference
// keeps the scene's value.
Knob unit_knob(const std::string& name, const std::string& what, std::vector<std::string> values, double baseline,
               const std::string& pointer) {
  return bounded_knob(name, what, std::move(values), num(baseline), "", pointer, {0, 1, "numbers in [0, 1]"});
}

}  // namespace

namespace {

// Resolution (every procedural mesh's h) and the time step, as factors of the scene's.
void add_discretisation_knobs(const sim::Scene& base, std::vector<Knob>& k) {
  const json& doc = base.normalized;
  std::vector<std::pair<int, double>> hs;
  for (size_t i = 0; i < doc["bodies"].size(); ++i) {
    const json& m = doc["bodies"][i]["mesh"];
    if (m.contains("h")) hs.emplace_back(static_cast<int>(i), m["h"].get<double>());
  }
  if (!hs.empty())
    k.push_back({"resolution",
                 "mesh spacing h × value (every procedural mesh)",
                 {"2", "1.5", "1", "0.75"},
                 "1",
                 "",
                 [hs](const std::string& v) {
                   const double f = parse_number("resolution", v);
                   std::vector<std::string> s;
                   for (auto [i, h] : hs) s.push_back("/bodies/" + std::to_string(i) + "/mesh/h=" + num(h * f));
                   return s;
                 }});
  const double dt = base.world.dt;
  k.push_back({"dt", "time step × value", {"4", "2", "1", "0.5"}, "1", "", [dt](const std::string& v) {
                 return std::vector<std::string>{"/simulation/dt=" + num(dt * parse_number("dt", v))};
               }});
}

// The corotational solve's CG, preconditioner and stiffness reuse; the deformable model.
void add_solver_knobs(const sim::Scene& base, std::vector<Knob>& k) {
  bool any_fem = false;
  for (const auto& b : base.bodies) any_fem |= b.model == "corotational";
  if (any_fem) {
    const auto& so = base.world.solver;
    k.push_back({"solver",
                 "CG relative tolerance / iteration cap",
                 {short_num(1e-2) + "/60", short_num(1e-3) + "/60", short_num(1e-4) + "/60", short_num(1e-5) + "/60",
                  short_num(1e-6) + "/300"},  // formatted as the baseline is, so it is found among them
                 short_num(so.cg_tolerance) + "/" + std::to_string(so.cg_max_iterations),
                 "1e-8/2000",
                 [](const std::string& v) {
                   const auto slash = v.find('/');
                   const double tol = parse_number("solver", v.substr(0, slash));
                   std::vector<std::string> s{"/simulation/solver/cg_tolerance=" + num(tol)};
                   if (slash != std::string::npos)
                     s.push_back("/simulation/solver/cg_max_iterations=" +
                                 std::to_string(static_cast<int>(parse_number("solver", v.substr(slash + 1)))));
                   return s;
                 }});
    // The same tolerance either way: a pure time knob (the accuracy columns should agree).
    k.push_back(choice_knob("preconditioner", "CG preconditioner (same tolerance)", {"block_jacobi", "ssor"},
                            so.preconditioner == sim::Preconditioner::Ssor ? "ssor" : "block_jacobi", "",
                            "/simulation/solver/preconditioner"));
    k.push_back(bounded_knob("stiffness_reuse", "stiffness rebuilt after a tet turns this far (rad); 0 = every step",
                             {"0", short_num(1e-4), short_num(1e-3), short_num(1e-2), short_num(0.1)},
                             short_num(so.stiffness_reuse), "0", "/simulation/solver/stiffness_reuse",
                             {0, 0.1, "an angle in [0, 0.1] rad"}));
  }
  const int nb = static_cast<int>(base.bodies.size());
  std::vector<int> two_way;  // XPBD reports no reactions: its rows attach one way
  for (int i = 0; i < nb; ++i)
    if (base.bodies[i].attach_two_way) two_way.push_back(i);
  k.push_back({"model",
               two_way.empty() ? "deformable model of every body"
                               : "deformable model of every body (XPBD: attachments one way)",
               {"corotational", "xpbd"},
               base.bodies[0].model,
               "corotational",
               [nb, two_way](const std::string& v) {
                 if (v != "corotational" && v != "xpbd")
                   throw sim::InputError("--values model: expected corotational or xpbd, found '" + v + "'");
                 std::vector<std::string> s;
                 for (int i = 0; i < nb; ++i) s.push_back("/bodies/" + std::to_string(i) + "/model=" + v);
                 if (v == "xpbd")
                   for (int i : two_way) s.push_back("/bodies/" + std::to_string(i) + "/attach/two_way=false");
                 return s;
               }});
}

// The response: depth approach, λ, μ, the share ramp, cancel_elastic and θ, where the method has them.
void add_response_knobs(const sim::Scene& base, std::vector<Knob>& k) {
  const auto& rp = base.world.response;
  k.push_back(choice_knob("depth", "penetration depth approach", {"close_features", "closest_surface"},
                          rp.depth == sim::DepthMethod::CloseFeatures ? "close_features" : "closest_surface",
                          "close_features", "/simulation/response/depth"));
  if (rp.method == sim::Method::Paper) {
    k.push_back(unit_knob("attenuation", "λ, attenuation of stages 3–4", {"0.25", "0.5", "0.75", "1"}, rp.attenuation,
                          "/simulation/response/attenuation"));
    k.push_back(unit_knob("mu", "μ, share of a body's points that respond (stage 4)", {"0.1", "0.3", "0.6"}, rp.mu,
                          "/simulation/response/mu"));
    k.push_back(unit_knob("share_ramp", "stage 3's share ramp, × the mean edge (0: eq. 3–4 as printed)",
                          {"0", "0.03", "0.1", "0.3"}, rp.share_ramp, "/simulation/response/share_ramp"));
  }
  if (rp.method == sim::Method::Paper || rp.method == sim::Method::Intersected)
    k.push_back(choice_knob("cancel_elastic", "stage 2 also cancels the standing elastic force (false: eq. 1 as printed)",
                            {"false", "true"}, rp.cancel_elastic ? "true" : "false", "",
                            "/simulation/response/cancel_elastic"));
  if ((rp.method == sim::Method::Paper || rp.method == sim::Method::Intersected) && rp.effective_mass) {
    // θ trades depth for a calmer resting contact (fewer CG iterations): README, speed section.
    k.push_back(unit_knob("stiffness_share", "θ, stiffness share of the effective mass (eq. 1)", {"0.5", "0.75", "1"},
                          rp.stiffness_share, "/simulation/response/stiffness_share"));
  }
}

}  // namespace

std::vector<Knob> make_knobs(const sim::Scene& base) {
  std::vector<Knob> k;
  add_discretisation_knobs(base, k);
  add_solver_knobs(base, k);
  add_response_knobs(base, k);
  // The finest resolution and time step are the smallest factors swept or by default; λ, μ, the ramp and θ keep the scene's.
  for (auto& kn : k) {
    if (kn.finest.empty()) kn.finest = kn.name == "resolution" || kn.name == "dt" ? "" : kn.baseline;
    kn.defaults = kn.values;
  }
  return k;
}

void finish_knobs(std::vector<Knob>& k) {
  for (auto& kn : k) {
    // A value spelt otherwise than the scene's own ("1e-3/60" for "0.001/60") is the scene's row.
    std::vector<std::string> vals;
    for (const auto& v : kn.values) {
      const std::string& same = v != kn.baseline && kn.sets(v) == kn.sets(kn.baseline) ? kn.baseline : v;
      if (std::find(vals.begin(), vals.end(), same) == vals.end()) vals.push_back(same);
    }
    kn.values = std::move(vals);
    if (std::find(kn.values.begin(), kn.values.end(), kn.baseline) == kn.values.end()) kn.values.push_back(kn.baseline);
    if (kn.name == "resolution" || kn.name == "dt") {
      // Over the default values too: --values dt=2 sweeps less, it does not coarsen the reference.
      double m = 1e300;
      for (const auto* vs : {&kn.values, &kn.defaults})
        for (const auto& v : *vs) m = std::min(m, parse_number(kn.name, v));
      for (const auto* vs : {&kn.defaults, &kn.values})
        for (const auto& v : *vs)
          if (parse_number(kn.name, v) == m) kn.finest = v;
      std::sort(kn.values.begin(), kn.values.end(), [&](const std::string& a, const std::string& b) {
        return parse_number(kn.name, a) > parse_number(kn.name, b);
      });
    }
  }
}

}  // namespace app
