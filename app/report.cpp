#include "report.hpp"

#include <unistd.h>

#include <cstdio>
#include <ctime>
#include <fstream>

#ifdef SOFTCONTACT_HAVE_RENDER
#include "render/context.hpp"
#include "sim/io/atomic_file.hpp"
#include "render/png_writer.hpp"
#endif

namespace app {

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

std::string short_num(double v) {
  std::string s = num(v);
  for (const char* e : {"e-0", "e+0"})
    if (auto p = s.find(e); p != std::string::npos) s.erase(p + 2, 1);
  return s;
}

std::string machine_line() {
  std::string cpu = "unknown CPU";
  std::ifstream f("/proc/cpuinfo");
  for (std::string line; std::getline(f, line);)
    if (line.rfind("model name", 0) == 0) {
      cpu = line.substr(line.find(':') + 2);
      break;
    }
  return cpu + ", " + std::to_string(sysconf(_SC_NPROCESSORS_ONLN)) + " cores online";
}

std::string today() {
  char b[32];
  const std::time_t t = std::time(nullptr);
  std::strftime(b, sizeof b, "%Y-%m-%d", std::gmtime(&t));
  return b;
}

#ifdef SOFTCONTACT_HAVE_RENDER
const render::Rgb kPalette[10] = {
    {0.85f, 0.1f, 0.1f}, {0.1f, 0.35f, 0.85f}, {0.1f, 0.6f, 0.2f},   {0.6f, 0.3f, 0.7f},
    {0.9f, 0.55f, 0.0f}, {0.0f, 0.6f, 0.65f},  {0.55f, 0.35f, 0.2f}, {0.95f, 0.4f, 0.7f},
    {0.55f, 0.6f, 0.0f}, {0.45f, 0.45f, 0.45f}};  // ten: one per study knob, none repeated
void write_plot(const std::string& backend, const render::Plot& pl, const std::filesystem::path& file) {
  auto ctx = render::create_context(backend);
  render::Renderer renderer(*ctx);
  write_plot_files(pl, file, renderer.plot(pl, 1200, 700));
}

void write_plot_files(const render::Plot& pl, const std::filesystem::path& png, const render::Image& img) {
  render::write_png(png.string(), img);
  std::filesystem::path svg = png;
  svg.replace_extension(".svg");
  sim::write_file_atomic(svg.string(), render::plot_svg(pl, img.width, img.height));
}
#endif

}  // namespace app
