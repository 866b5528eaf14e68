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

// What a plot is drawn on: pixels with y down, colours 0–1. The layout (axes, ticks, labels,
// legend) is written once against this, for the rasteriser (ImGui) and the SVG writer alike.
class PlotCanvas {
 public:
  struct P {
    float x, y;
  };
  virtual ~PlotCanvas() = default;
  virtual void line(P a, P b, const Rgb& c, float width) = 0;
  virtual void polyline(const std::vector<P>& pts, const Rgb& c, float width) = 0;
  virtual void rect(P lo, P hi, const Rgb& c) = 0;  // outline
  virtual void fill(P lo, P hi, const Rgb& c) = 0;  // filled
  virtual void disc(P c, float r, const Rgb& col) = 0;
  enum class Size { body, title };
  // Text with its top-left corner at p; text_width in the same pixels.
  virtual void text(P p, const std::string& s, const Rgb& c, Size size = Size::body) = 0;
  virtual float text_width(const std::string& s, Size size = Size::body) = 0;
  virtual float line_height(Size size = Size::body) = 0;
};

// Lays out pl over width × height pixels on the canvas.
void draw_plot(const Plot& pl, int width, int height, PlotCanvas& canvas);

// One ImGui frame (NewFrame … Render) drawing pl over width × height pixels; the caller holds
// the ImGui context and rasterises the draw data.
void build_plot(const Plot& pl, int width, int height);

// The same plot as an SVG document (vector, for a paper), text in DejaVu Sans / a sans-serif.
std::string plot_svg(const Plot& pl, int width, int height);

}  // namespace render
