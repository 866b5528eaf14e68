// Drawing helpers over ImGui's draw lists shared by the HUD and the plots.
#pragma once
#include <imgui.h>

#include <algorithm>
#include <cstddef>

namespace render {

// A polyline of any length: ImGui indexes with 16 bits, so long ones go in chunks of 4000
// segments, each starting where the last ended.
inline void add_long_polyline(ImDrawList* dl, const ImVec2* pts, size_t n, ImU32 col, float width) {
  for (size_t a = 0; a + 1 < n; a += 4000)
    dl->AddPolyline(pts + a, static_cast<int>(std::min<size_t>(4001, n - a)), col, ImDrawFlags_None, width);
}

}  // namespace render
