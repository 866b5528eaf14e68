#include "plot.hpp"

#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace render {

void build_plot(const Plot& pl, int width, int height) {
  ImGuiIO& io = ImGui::GetIO();
  io.DisplaySize = ImVec2(float(width), float(height));
  io.DeltaTime = 1.0f / 30.0f;
  ImGui::NewFrame();
  ImDrawList* dl = ImGui::GetBackgroundDrawList();
  // Data range (in log10 units on a logarithmic axis).
  auto tx = [&](double x) { return pl.log_x ? (x > 0 ? std::log10(x) : NAN) : x; };
  auto ty = [&](double y) { return pl.log_y ? (y > 0 ? std::log10(y) : NAN) : y; };
  double x0 = 1e300, x1 = -1e300, y0 = pl.log_y ? 1e300 : 0, y1 = -1e300;
  for (const auto& se : pl.series)
    for (size_t i = 0; i < se.x.size() && i < se.y.size(); ++i) {
      const double x = tx(se.x[i]), y = ty(se.y[i]);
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
  const float L = 80, R = float(width) - 20, T = 40, B = float(height) - 50;
  auto X = [&](double x) { return L + float((x - x0) / (x1 - x0)) * (R - L); };
  auto Y = [&](double y) { return B - float((y - y0) / (y1 - y0)) * (B - T); };
  const ImU32 ink = IM_COL32(40, 40, 40, 255), grid = IM_COL32(225, 225, 225, 255);
  auto nice_step = [](double range) {
    const double raw = range / 6, p10 = std::pow(10.0, std::floor(std::log10(raw)));
    const double m = raw / p10;
    return p10 * (m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10);
  };
  // Tick positions in axis units; on a log axis decades, plus 2 and 5 when few decades show.
  auto ticks = [&](double a, double b, bool log) {
    std::vector<double> t;
    if (!log) {
      const double st = nice_step(b - a);
      for (double v = std::ceil(a / st) * st; v <= b + 1e-12; v += st) t.push_back(v);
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
  };
  char buf[64];
  for (double x : ticks(x0, x1, pl.log_x)) {
    dl->AddLine(ImVec2(X(x), T), ImVec2(X(x), B), grid);
    const double v = pl.log_x ? std::pow(10.0, x) : x;
    std::snprintf(buf, sizeof buf, "%.3g", std::abs(v) < 1e-12 ? 0.0 : v);
    dl->AddText(ImVec2(X(x) - 10, B + 6), ink, buf);
  }
  for (double y : ticks(y0, y1, pl.log_y)) {
    dl->AddLine(ImVec2(L, Y(y)), ImVec2(R, Y(y)), grid);
    const double v = pl.log_y ? std::pow(10.0, y) : y;
    std::snprintf(buf, sizeof buf, "%.3g", std::abs(v) < 1e-12 ? 0.0 : v);
    dl->AddText(ImVec2(8, Y(y) - 7), ink, buf);
  }
  dl->AddRect(ImVec2(L, T), ImVec2(R, B), ink);
  dl->AddText(ImVec2(L, 4), ink, pl.title.c_str());
  dl->AddText(ImVec2((L + R) / 2 - 30, B + 26), ink, pl.xlabel.c_str());
  dl->AddText(ImVec2(8, T - 22), ink, pl.ylabel.c_str());
  float ly = T + 10;
  // Legend in the top-right corner, as wide as its longest label (plus a 30 px swatch).
  float label_w = 0;
  for (const auto& se : pl.series) label_w = std::max(label_w, ImGui::CalcTextSize(se.name.c_str()).x);
  const float lx = std::max(L + 10.0f, R - 10.0f - 38.0f - label_w);
  for (const auto& se : pl.series) {
    const ImU32 col = IM_COL32(int(se.color[0] * 255), int(se.color[1] * 255), int(se.color[2] * 255), 255);
    std::vector<ImVec2> pts;
    pts.reserve(se.x.size());
    for (size_t i = 0; i < se.x.size() && i < se.y.size(); ++i) {
      const double x = tx(se.x[i]), y = ty(se.y[i]);
      if (!std::isfinite(x) || !std::isfinite(y)) continue;
      pts.emplace_back(X(x), Y(y));
      if (i < se.labels.size() && !se.labels[i].empty())
        dl->AddText(ImVec2(pts.back().x + 6, pts.back().y - 16), col, se.labels[i].c_str());
    }
    // ImGui polylines index with 16-bit indices: draw long series in chunks.
    if (se.line)
      for (size_t a = 0; a + 1 < pts.size(); a += 4000) {
        const size_t n = std::min<size_t>(4001, pts.size() - a);
        dl->AddPolyline(pts.data() + a, static_cast<int>(n), col, ImDrawFlags_None, 1.6f);
      }
    if (se.markers)
      for (const auto& p : pts) dl->AddCircleFilled(p, 4.5f, col, 12);
    if (se.line) dl->AddLine(ImVec2(lx, ly + 7), ImVec2(lx + 30, ly + 7), col, 3.0f);
    if (se.markers) dl->AddCircleFilled(ImVec2(lx + 15, ly + 7), 4.5f, col, 12);
    dl->AddText(ImVec2(lx + 38, ly), ink, se.name.c_str());
    ly += 18;
  }
  ImGui::Render();
}

}  // namespace render
