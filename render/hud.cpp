#include "hud.hpp"

#include <imgui.h>

#include <algorithm>
#include <cstdio>
#include <vector>

#include "imgui_draw.hpp"

namespace render {

namespace {

ImU32 im(const Rgb& c, float a = 1) { return ImGui::ColorConvertFloat4ToU32(ImVec4(c[0], c[1], c[2], a)); }

// "● name n" on the current line; a set that is not drawn gets no swatch, only its count.
void legend_item(const Rgb& c, const char* name, int n, bool drawn) {
  ImDrawList* dl = ImGui::GetWindowDrawList();
  const float h = ImGui::GetTextLineHeight();
  const ImVec2 p = ImGui::GetCursorScreenPos();
  const ImVec2 centre(p.x + h * 0.5f, p.y + h * 0.55f);
  if (drawn) {
    dl->AddCircleFilled(centre, h * 0.36f, IM_COL32(15, 15, 20, 255), 16);
    dl->AddCircleFilled(centre, h * 0.27f, im(c), 16);
    ImGui::Dummy(ImVec2(h, h));
    ImGui::SameLine(0, 3);
  }
  if (n >= 0) ImGui::Text("%s %d", name, n);
  else ImGui::TextUnformatted(name);
  ImGui::SameLine(0, 12);
}

// |F| over the last seconds: a framed plot with the force axis (N) on the left and the time axis
// (s before now) below; the title is a text line above, so nothing overlaps the curve.
void force_plot(const HudInfo& h, float w, float ht) {
  const std::vector<float>& v = h.force_history;
  const float mx = std::max(*std::max_element(v.begin(), v.end()), 1e-6f) * 1.1f;
  char top[32], left[32];
  std::snprintf(top, sizeof top, "%.3g", double(mx));
  std::snprintf(left, sizeof left, "-%.1f", h.history_seconds);
  ImGui::TextColored(ImVec4(0.8f, 0.8f, 0.82f, 1.0f), "|F| (N) over the last %.1f s", h.history_seconds);
  const float lab = ImGui::CalcTextSize(top).x + 6, lh = ImGui::GetTextLineHeight();
  const ImVec2 o = ImGui::GetCursorScreenPos();
  ImGui::Dummy(ImVec2(w, ht + lh + 2));
  ImDrawList* dl = ImGui::GetWindowDrawList();
  const ImVec2 lo(o.x + lab, o.y + 2), hi(o.x + w, o.y + ht);
  const ImU32 ink = IM_COL32(200, 200, 205, 255), faint = IM_COL32(200, 200, 205, 60);
  dl->AddRectFilled(lo, hi, IM_COL32(30, 40, 60, 200));
  dl->AddLine(ImVec2(lo.x, (lo.y + hi.y) / 2), ImVec2(hi.x, (lo.y + hi.y) / 2), faint);
  dl->AddRect(lo, hi, ink);
  dl->AddText(ImVec2(o.x, lo.y - 2), ink, top);
  dl->AddText(ImVec2(o.x + lab - ImGui::CalcTextSize("0").x - 6, hi.y - lh + 1), ink, "0");
  dl->AddText(ImVec2(lo.x, hi.y + 1), ink, left);
  dl->AddText(ImVec2(hi.x - ImGui::CalcTextSize("now").x, hi.y + 1), ink, "now");
  dl->AddText(ImVec2((lo.x + hi.x) / 2 - ImGui::CalcTextSize("t (s)").x / 2, hi.y + 1), ink, "t (s)");
  std::vector<ImVec2> pts(v.size());
  // The history fills the window from the right ("now") as the run starts.
  const float span = (hi.x - lo.x) * std::clamp(float(h.history_filled), 0.0f, 1.0f);
  const float dx = v.size() > 1 ? span / float(v.size() - 1) : 0;
  for (size_t i = 0; i < v.size(); ++i)
    pts[i] = ImVec2(hi.x - span + dx * float(i), hi.y - (hi.y - lo.y) * std::clamp(v[i] / mx, 0.0f, 1.0f));
  add_long_polyline(dl, pts.data(), pts.size(), IM_COL32(255, 214, 60, 255), 1.5f);
}

}  // namespace

void build_hud(const std::vector<Panel>& panels, const RenderOptions& o, int cols, int pw, int ph) {
  ImGuiIO& io = ImGui::GetIO();
  io.DisplaySize = ImVec2(float(o.width), float(o.height));
  io.DeltaTime = 1.0f / 30.0f;  // fixed: reproducible frames
  ImGui::NewFrame();
  for (size_t i = 0; i < panels.size(); ++i) {
    const Panel& p = panels[i];
    const sim::FrameSnapshot& f = *p.frame;
    char id[32];
    std::snprintf(id, sizeof id, "##panel%zu", i);
    ImGui::SetNextWindowPos(ImVec2(float(int(i) % cols * pw) + 10.0f, float(int(i) / cols * ph) + 10.0f),
                            ImGuiCond_Always);
    ImGui::SetNextWindowBgAlpha(0.72f);
    ImGui::Begin(id, nullptr,
                 ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoSavedSettings |
                     ImGuiWindowFlags_NoFocusOnAppearing | ImGuiWindowFlags_NoNav | ImGuiWindowFlags_NoInputs);
    if (!p.label.empty()) ImGui::TextColored(ImVec4(1.0f, 0.85f, 0.3f, 1.0f), "%s", p.label.c_str());
    // A small panel (a compare grid's) gets a compact HUD that leaves the scene's centre free:
    // no scene line, no method line under a label that names it, a shorter force plot.
    const bool compact = ph < 480;
    if (o.hud) {
      if (!compact && !p.hud.scene.empty()) ImGui::Text("scene   %s", p.hud.scene.c_str());
      if (!p.hud.method.empty() && !(compact && p.label == p.hud.method))
        ImGui::Text("method  %s", p.hud.method.c_str());
      ImGui::Text("t = %.3f s   step %d", f.t, f.step);
      if (!p.hud.timing.empty()) ImGui::Text("%s", p.hud.timing.c_str());
      // The legend: each set's swatch in the colour it is drawn with, and its size this step.
      legend_item(o.colliding_color, "colliding", f.n_colliding, true);
      legend_item(o.border_color, "border", f.n_border, o.show_border);
      legend_item(o.stage4_color, "stage-4", f.n_stage4, true);
      if (f.has_probe) legend_item(o.probe_color, "probe", -1, true);
      ImGui::NewLine();
      if (f.has_probe) {
        ImGui::Text("probe feedback |F| = %.4f N", f.probe_force.norm());
        if (!p.hud.force_history.empty())
          force_plot(p.hud, compact ? std::min(240.0f, float(pw) - 40.0f) : std::min(320.0f, float(pw) - 40.0f),
                     compact ? 44.0f : 80.0f);
      }
    }
    ImGui::End();
  }
  ImGui::Render();
}

}  // namespace render
