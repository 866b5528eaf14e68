// Offline line plots (force continuity, accuracy against time, Hertz): the data, and the ImGui
// drawing of axes, ticks, labels, series and legend that the renderer rasterises.
#pragma once
#include <array>
#include <string>
#include <vector>

namespace render {

using Rgb = std::array<float, 3>;

// A line plot (the force-continuity figure), drawn by the renderer's own ImGui pass.
struct Plot {
  struct Series {
    std::string name;
    Rgb color = {0, 0, 0};
    std::vector<double> x, y;
    bool line = true;                 // join the points in order
    bool markers = false;             // a dot at each point
    std::vector<std::string> labels;  // per point, drawn beside it in the series' colour (empty: none)
  };
  std::string title, xlabel, ylabel;
  bool log_x = false, log_y = false;  // logarithmic axes (points <= 0 are left out)
  std::vector<Series> series;
};

// One ImGui frame (NewFrame … Render) drawing pl over width × height pixels; the caller holds
// the ImGui context and rasterises the draw data.
void build_plot(const Plot& pl, int width, int height);

}  // namespace render
