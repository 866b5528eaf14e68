#include "plot.hpp"

#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "imgui_draw.hpp"

#include "fonts.hpp"

namespace render {

namespace {

double nice_step(double range) {
  const double raw = range / 6, p10 = std::pow(10.0, std::floor(std::log10(raw)));
  const double m = raw / p10;
  return p10 * (m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10);
}

// Tick positions in axis units; on a log axis decades, plus 2 and 5 when few decades show.
std::vector<double> ticks(double a, double b, bool log) {
  std::vector<double> t;
  if (!log) {
    const double st = nice_step(b - a);
    for (double v = std::ceil(a / st) * st; v <= b + 1e-12 * std::abs(b); v += st) t.push_back(v);
    return t;
  }
  const bool fine = b - a < 3;
  for (double d = std::floor(a); d <= b; d += 1)
    for (double m : {1.0, 2.0, 5.0}) {
      if (m != 1.0 && !fine) continue;
      const double v = d + std::log10(m);
      if (v >= a && v <= b) t.push_back(v);
    }
  return t;
}

ImU32 imcol(const Rgb& c) {
  auto b = [](float v) { return static_cast<int>(std::clamp(v, 0.0f, 1.0f) * 255.0f + 0.5f); };
  return IM_COL32(b(c[0]), b(c[1]), b(c[2]), 255);
}

// The rasterised plot: ImGui's background draw list.
class ImGuiCanvas : public PlotCanvas {
 public:
  explicit ImGuiCanvas(ImDrawList* dl) : dl_(dl) {}
  void line(P a, P b, const Rgb& c, float w) override { dl_->AddLine({a.x, a.y}, {b.x, b.y}, imcol(c), w); }
  void polyline(const std::vector<P>& pts, const Rgb& c, float w) override {
    add_long_polyline(dl_, reinterpret_cast<const ImVec2*>(pts.data()), pts.size(), imcol(c), w);
  }
  void rect(P lo, P hi, const Rgb& c) override { dl_->AddRect({lo.x, lo.y}, {hi.x, hi.y}, imcol(c)); }
  void fill(P lo, P hi, const Rgb& c) override { dl_->AddRectFilled({lo.x, lo.y}, {hi.x, hi.y}, imcol(c)); }
  void disc(P c, float r, const Rgb& col) override { dl_->AddCircleFilled({c.x, c.y}, r, imcol(col), 16); }
  void text(P p, const std::string& s, const Rgb& c, Size size) override {
    ImFont* f = pick(size);
    dl_->AddText(f, f->FontSize, {p.x, p.y}, imcol(c), s.c_str());
  }
  float text_width(const std::string& s, Size size) override {
    ImFont* f = pick(size);
    return f->CalcTextSizeA(f->FontSize, 1e9f, 0, s.c_str()).x;
  }
  float line_height(Size size) override { return pick(size)->FontSize; }

 private:
  static ImFont* pick(Size s) { return font(s == Size::title ? Font::plot_title : Font::plot); }
  ImDrawList* dl_;
};
static_assert(sizeof(PlotCanvas::P) == sizeof(ImVec2));

}  // namespace

namespace {

// The plot's data range (in log10 units on a logarithmic axis) and where it lands on the canvas.
struct PlotFrame {
  const Plot& pl;
  double x0 = 1e300, x1 = -1e300, y0 = 0, y1 = -1e300;
  float L = 0, R = 0, T = 0, B = 0;
  double tx(double x) const { return pl.log_x ? (x > 0 ? std::log10(x) : NAN) : x; }
  double ty(double y) const { return pl.log_y ? (y > 0 ? std::log10(y) : NAN) : y; }
  float X(double x) const { return L + float((x - x0) / (x1 - x0)) * (R - L); }
  float Y(double y) const { return B - float((y - y0) / (y1 - y0)) * (B - T); }
};

void data_range(PlotFrame& f) {
  const Plot& pl = f.pl;
  double &x0 = f.x0, &x1 = f.x1, &y0 = f.y0, &y1 = f.y1;
  y0 = pl.log_y ? 1e300 : 0;
  for (const auto& se : pl.series)
    for (size_t i = 0; i < se.x.size() && i < se.y.size(); ++i) {
      const double x = f.tx(se.x[i]), y = f.ty(se.y[i]);
      if (!std::isfinite(x) || !std::isfinite(y)) continue;
      x0 = std::min(x0, x), x1 = std::max(x1, x);
      y0 = std::min(y0, y), y1 = std::max(y1, y);
    }
  if (!(x1 > x0)) x0 = (x0 < 1e299 ? x0 : 0) - 0.5, x1 = x0 + 1;
  if (!(y1 > y0)) y0 = (y0 < 1e299 ? y0 : 0) - (pl.log_y ? 0.5 : 0), y1 = y0 + 1;
  if (pl.log_x) {
    const double m = 0.05 * (x1 - x0);
    x0 -= m, x1 += m;
  }
  if (pl.log_y) y0 -= 0.05 * (y1 - y0);
  y1 += 0.05 * (y1 - y0);
}

std::string tick_text(double v, bool log) {
  char buf[64];
  v = log ? std::pow(10.0, v) : v;
  std::snprintf(buf, sizeof buf, "%.3g", std::abs(v) < 1e-12 ? 0.0 : v);
  return std::string(buf);
}

const Rgb kInk = {0.12f, 0.12f, 0.12f}, kGrid = {0.88f, 0.88f, 0.88f};

// The margins (the widest y tick label sets the left one; the title, then the y label on its own
// line above the axes: nothing overlaps the data), the grid, ticks, frame and labels.
void draw_axes(PlotFrame& f, int width, int height, PlotCanvas& cv) {
  const Plot& pl = f.pl;
  const float lh = cv.line_height(), th = cv.line_height(PlotCanvas::Size::title);
  const std::vector<double> xt = ticks(f.x0, f.x1, pl.log_x), yt = ticks(f.y0, f.y1, pl.log_y);
  float ytw = 0;
  for (double y : yt) ytw = std::max(ytw, cv.text_width(tick_text(y, pl.log_y)));
  f.L = std::max(60.0f, ytw + 22.0f), f.R = float(width) - 24, f.T = 14 + th + 10 + lh + 10;
  f.B = float(height) - (2 * lh + 26);
  const float L = f.L, R = f.R, T = f.T, B = f.B;
  for (double x : xt) {
    cv.line({f.X(x), T}, {f.X(x), B}, kGrid, 1);
    cv.line({f.X(x), B}, {f.X(x), B + 5}, kInk, 1);
    const std::string s = tick_text(x, pl.log_x);
    cv.text({f.X(x) - cv.text_width(s) / 2, B + 8}, s, kInk);
  }
  for (double y : yt) {
    cv.line({L, f.Y(y)}, {R, f.Y(y)}, kGrid, 1);
    cv.line({L - 5, f.Y(y)}, {L, f.Y(y)}, kInk, 1);
    const std::string s = tick_text(y, pl.log_y);
    cv.text({L - 8 - cv.text_width(s), f.Y(y) - lh / 2}, s, kInk);
  }
  cv.rect({L, T}, {R, B}, kInk);
  cv.text({L, 14}, pl.title, kInk, PlotCanvas::Size::title);
  cv.text({(L + R) / 2 - cv.text_width(pl.xlabel) / 2, B + 14 + lh}, pl.xlabel, kInk);
  cv.text({std::max(4.0f, L - ytw - 14), T - lh - 8}, pl.ylabel, kInk);
}

void draw_series(const PlotFrame& f, PlotCanvas& cv) {
  using P = PlotCanvas::P;
  const float lh = cv.line_height();
  for (const auto& se : f.pl.series) {
    std::vector<P> pts;
    pts.reserve(se.x.size());
    for (size_t i = 0; i < se.x.size() && i < se.y.size(); ++i) {
      const double x = f.tx(se.x[i]), y = f.ty(se.y[i]);
      if (!std::isfinite(x) || !std::isfinite(y)) continue;
      pts.push_back({f.X(x), f.Y(y)});
      if (i < se.labels.size() && !se.labels[i].empty())
        cv.text({pts.back().x + 7, pts.back().y - lh - 2}, se.labels[i], se.color);
    }
    if (se.line) cv.polyline(pts, se.color, 1.6f);
    if (se.markers)
      for (const auto& p : pts) cv.disc(p, 4.5f, se.color);
  }
}

// The legend on white, in the top corner (right or left) that covers fewer data points.
void draw_legend(const PlotFrame& f, PlotCanvas& cv) {
  const Plot& pl = f.pl;
  const float lh = cv.line_height(), L = f.L, R = f.R, T = f.T;
  float label_w = 0;
  for (const auto& se : pl.series) label_w = std::max(label_w, cv.text_width(se.name));
  const float lw = 38.0f + label_w + 10.0f, lhh = float(pl.series.size()) * (lh + 4) + 12.0f;
  const float right = std::max(L + 10.0f, R - 10.0f - lw), left = L + 10.0f;
  auto covered = [&](float x) {
    size_t n = 0;
    for (const auto& se : pl.series)
      for (size_t i = 0; i < se.x.size() && i < se.y.size(); ++i) {
        const double a = f.tx(se.x[i]), b = f.ty(se.y[i]);
        if (!std::isfinite(a) || !std::isfinite(b)) continue;
        const float px = f.X(a), py = f.Y(b);
        n += px >= x && px <= x + lw && py >= T + 4 && py <= T + 4 + lhh;
      }
    return n;
  };
  const float lx = covered(left) < covered(right) ? left : right;
  float ly = T + 10;
  if (!pl.series.empty()) {
    cv.fill({lx - 4, T + 4}, {lx + lw, T + 4 + lhh}, {1, 1, 1});
    cv.rect({lx - 4, T + 4}, {lx + lw, T + 4 + lhh}, kGrid);
  }
  for (const auto& se : pl.series) {
    if (se.line) cv.line({lx, ly + lh / 2}, {lx + 30, ly + lh / 2}, se.color, 3.0f);
    if (se.markers) cv.disc({lx + 15, ly + lh / 2}, 4.5f, se.color);
    cv.text({lx + 38, ly}, se.name, kInk);
    ly += lh + 4;
  }
}

}  // namespace

void draw_plot(const Plot& pl, int width, int height, PlotCanvas& cv) {
  PlotFrame f{pl};
  data_range(f);
  draw_axes(f, width, height, cv);
  draw_series(f, cv);
  draw_legend(f, cv);
}

void build_plot(const Plot& pl, int width, int height) {
  ImGuiIO& io = ImGui::GetIO();
  io.DisplaySize = ImVec2(float(width), float(height));
  io.DeltaTime = 1.0f / 30.0f;
  ImGui::NewFrame();
  ImGuiCanvas cv(ImGui::GetBackgroundDrawList());
  draw_plot(pl, width, height, cv);
  ImGui::Render();
}

}  // namespace render
