#include "fonts.hpp"

#include <imgui.h>

#include <filesystem>

namespace render {

namespace {
constexpr const char* kSans = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
constexpr float kSize[] = {15.0f, 17.0f, 19.0f};  // px: hud, plot, plot_title
// Latin-1, Greek (λ, μ, Δ), and the dashes, arrows and maths signs the labels use.
constexpr ImWchar kRanges[] = {0x0020, 0x00FF, 0x0370, 0x03FF, 0x2010, 0x2027, 0x2190, 0x2193,
                               0x2212, 0x2212, 0x2248, 0x2248, 0x2264, 0x2265, 0};
}  // namespace

bool load_fonts(ImFontAtlas& atlas) {
  std::error_code ec;
  const bool have = std::filesystem::is_regular_file(kSans, ec);
  for (float px : kSize) {
    ImFont* f = have ? atlas.AddFontFromFileTTF(kSans, px, nullptr, kRanges) : nullptr;
    if (!f) atlas.AddFontDefault();
  }
  return have;
}

ImFont* font(Font f) {
  ImFontAtlas* a = ImGui::GetIO().Fonts;
  const int i = static_cast<int>(f);
  return i < a->Fonts.Size ? a->Fonts[i] : ImGui::GetFont();
}

}  // namespace render
