// What `study` and `hertz` share in their reports: number formatting, the machine and the date a
// measurement was taken on, the plots' palette and the plot writer.
#pragma once
#include <filesystem>
#include <string>

#ifdef SOFTCONTACT_HAVE_RENDER
#include "render/renderer.hpp"
#endif

namespace app {

std::string num(double v);        // %.6g
std::string short_num(double v);  // %g without the exponent's leading zero ("1e-5", as a user writes it)
std::string machine_line();       // CPU model and cores online
std::string today();              // UTC, YYYY-MM-DD

#ifdef SOFTCONTACT_HAVE_RENDER
extern const render::Rgb kPalette[10];  // ten: one per study knob, none repeated
constexpr size_t kColors = 10;
// The plot at 1200 × 700 px as a PNG, through a context of its own on `backend`, and as an SVG
// beside it (same name, .svg).
void write_plot(const std::string& backend, const render::Plot& pl, const std::filesystem::path& file);
// img (pl rasterised) to png, and pl as SVG of the same size beside it.
void write_plot_files(const render::Plot& pl, const std::filesystem::path& png, const render::Image& img);
#endif

}  // namespace app
