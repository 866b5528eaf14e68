// `hertz`: the feedback force of a sphere pressed into a block against Hertz's solution, per mesh
// spacing. In: a scene with one body and a probe moving down onto it. Out: DIR/hertz.csv,
// hertz_curves.csv, hertz.md, hertz.png, each written atomically.
#pragma once
#include <string>
#include <vector>

namespace app {

struct HertzOptions {
  std::string scene;  // one body, a probe moving down onto it
  std::string out = "out/hertz";
  std::vector<std::string> sets;
  std::vector<double> h;  // mesh spacings (m); empty: 5, 4, 3.2, 2.5 mm
  std::string backend = "osmesa";
  bool images = true;
  bool quiet = false;
};
int run_hertz(const HertzOptions& opt);

}  // namespace app
