// The HUD over each panel: label, scene and method, time and step, the contact-set counts in the
// point colours, the probe's feedback force and its recent history. ImGui commands only: the
// caller holds the ImGui context and draws the result.
#pragma once
#include <vector>

#include "renderer.hpp"

namespace render {

// One ImGui frame (NewFrame … Render) with a window per panel; panels in a grid of `cols`, each
// pw × ph pixels.
void build_hud(const std::vector<Panel>& panels, const RenderOptions& o, int cols, int pw, int ph);

}  // namespace render
