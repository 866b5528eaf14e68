#include "hud.hpp"

#include <imgui.h>

#include <algorithm>
#include <cstdio>

namespace render {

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
      ImGui::TextColored(ImVec4(1.0f, 0.35f, 0.35f, 1.0f), "colliding %d", f.n_colliding);
      ImGui::SameLine();
      ImGui::Text(" border %d", f.n_border);
      ImGui::SameLine();
      ImGui::TextColored(ImVec4(0.45f, 0.6f, 1.0f, 1.0f), " stage-4 %d", f.n_stage4);
      if (f.has_probe) {
        ImGui::Text("probe feedback |F| = %.4f N", f.probe_force.norm());
        if (!p.hud.force_history.empty()) {
          float mx = *std::max_element(p.hud.force_history.begin(), p.hud.force_history.end());
          char ov[48];
          std::snprintf(ov, sizeof ov, "|F| last %.1f s, max %.3f N", p.hud.history_seconds, mx);
          ImGui::PlotLines("##force", p.hud.force_history.data(), static_cast<int>(p.hud.force_history.size()), 0, ov,
                           0.0f, std::max(mx * 1.1f, 1e-6f),
                           compact ? ImVec2(std::min(230.0f, float(pw) - 40.0f), 36.0f)
                                   : ImVec2(std::min(300.0f, float(pw) - 40.0f), 70.0f));
        }
      }
    }
    ImGui::End();
  }
  ImGui::Render();
}

}  // namespace render
