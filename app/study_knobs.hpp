// The study's knobs: what each sweeps, its values, the scene's own value and the reference's,
// and the scene overrides a value makes.
#pragma once
#include <functional>
#include <string>
#include <vector>

#include "sim/io/scene.hpp"

namespace app {

// One knob: the values swept, the scene's own value and the reference's.
struct Knob {
  std::string name, what;
  std::vector<std::string> values;
  std::string baseline, finest;
  std::function<std::vector<std::string>(const std::string&)> sets;
  std::vector<std::string> defaults = {};  // the values swept unless --values replaces them
};

// The whole of v as a finite number, or NaN.
double to_number(const std::string& v);
// v as a positive number; throws InputError naming the knob otherwise.
double parse_number(const std::string& knob, const std::string& v);
// Every knob the scene supports, with its default values.
std::vector<Knob> make_knobs(const sim::Scene& base);
// Adds the scene's own value to each knob's values (a value setting what it sets becomes it); the
// resolution and dt knobs: the finest value swept or by default becomes the reference's, and the
// values are ordered coarse to fine.
void finish_knobs(std::vector<Knob>& k);

}  // namespace app
