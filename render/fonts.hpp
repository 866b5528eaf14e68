// The renderer's fonts: DejaVu Sans (Debian's fonts-dejavu-core) for the HUD and the plots, ImGui's
// built-in bitmap font where that file is missing (the frames then differ from the goldens).
#pragma once

struct ImFont;
struct ImFontAtlas;

namespace render {

enum class Font { hud, plot, plot_title };
// Adds the fonts to the atlas (once, before it is built); returns false if DejaVu was missing.
bool load_fonts(ImFontAtlas& atlas);
ImFont* font(Font f);  // of the current ImGui context's atlas (load_fonts first)

}  // namespace render
