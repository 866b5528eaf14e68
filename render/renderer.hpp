// The renderer: frame snapshots → RGBA images in memory (writing PNGs is a separate step).
// In: one or more panels (a snapshot, a camera, colours, a label, HUD data) and options.
// Out: an Image of options.width × options.height, rows top-down, 4× MSAA resolved.
// Invariants: no GL type in this header; GL errors are checked after every pass (throws).
#pragma once
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "camera.hpp"
#include "image.hpp"
#include "plot.hpp"
#include "sim/snapshot.hpp"
#include "sim/view.hpp"

namespace render {

class GlContext;

// Default colours by body name ("kidney", "tumour"/"tumor", others), clear of the point colours.
Rgb default_body_color(const std::string& name);

// The scene's drawing options (sim::DrawOptions: size, HUD, point sets, arrows) and the renderer's own.
struct RenderOptions : sim::DrawOptions {
  int msaa_samples = 4;  // 0 or 1 = off
  int columns = 0;       // panels per row; 0 = all in one row
  Rgb background = {0.93f, 0.93f, 0.94f};
  Rgb colliding_color = {0.86f, 0.08f, 0.08f};
  Rgb stage4_color = {0.10f, 0.25f, 0.92f};
  Rgb border_color = {0.10f, 0.70f, 0.20f};
  Rgb probe_color = {0.98f, 0.82f, 0.10f};
};

struct HudInfo {
  std::string scene, method;
  std::vector<float> force_history;  // |F| of the probe over the last seconds (N)
  double history_seconds = 0;
  double history_filled = 1;  // the share of the window the history covers so far (it ends at "now")
  std::string timing;         // a line of wall-clock figures (run --realtime), drawn when set
};

struct Panel {
  const sim::FrameSnapshot* frame = nullptr;
  Camera camera;
  std::vector<Rgb> colors;  // per body; empty = default_body_color
  std::string label;        // drawn at the panel's top-left (comparisons)
  HudInfo hud;
};

class Renderer {
 public:
  explicit Renderer(GlContext& ctx);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;
  // Panels are laid out in a grid of `columns` per row (default: one row), left to right, top to bottom.
  Image render(const std::vector<Panel>& panels, const RenderOptions& opt);
  // The same image into `out`, reusing its pixel storage: no allocation when it already has the
  // size (e.g. an image PngWriter::spare() handed back), whatever it held.
  void render_into(const std::vector<Panel>& panels, const RenderOptions& opt, Image& out);
  Image plot(const Plot& p, int width, int height);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace render
