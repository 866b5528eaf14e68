// The plot as SVG: the same layout as the rasterised plot (draw_plot), written as vector elements.
#include <cmath>
#include <cstdio>
#include <sstream>

#include "plot.hpp"

namespace render {

namespace {

std::string hex(const Rgb& c) {
  auto b = [](float v) { return static_cast<int>(std::fmin(std::fmax(v, 0.0f), 1.0f) * 255.0f + 0.5f); };
  char s[8];
  std::snprintf(s, sizeof s, "#%02x%02x%02x", b(c[0]), b(c[1]), b(c[2]));
  return s;
}

std::string escape(const std::string& s) {
  std::string o;
  for (char ch : s) {
    switch (ch) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      default: o += ch;
    }
  }
  return o;
}

class SvgCanvas : public PlotCanvas {
 public:
  std::ostringstream os;
  SvgCanvas() { os.precision(6); }
  void line(P a, P b, const Rgb& c, float w) override {
    os << "<line x1=\"" << a.x << "\" y1=\"" << a.y << "\" x2=\"" << b.x << "\" y2=\"" << b.y << "\" stroke=\""
       << hex(c) << "\" stroke-width=\"" << w << "\"/>\n";
  }
  void polyline(const std::vector<P>& pts, const Rgb& c, float w) override {
    if (pts.size() < 2) return;
    os << "<polyline fill=\"none\" stroke=\"" << hex(c) << "\" stroke-width=\"" << w
       << "\" stroke-linejoin=\"round\" points=\"";
    for (const auto& p : pts) os << p.x << ',' << p.y << ' ';
    os << "\"/>\n";
  }
  void rect(P lo, P hi, const Rgb& c) override {
    os << "<rect x=\"" << lo.x << "\" y=\"" << lo.y << "\" width=\"" << hi.x - lo.x << "\" height=\"" << hi.y - lo.y
       << "\" fill=\"none\" stroke=\"" << hex(c) << "\"/>\n";
  }
  void fill(P lo, P hi, const Rgb& c) override {
    os << "<rect x=\"" << lo.x << "\" y=\"" << lo.y << "\" width=\"" << hi.x - lo.x << "\" height=\"" << hi.y - lo.y
       << "\" fill=\"" << hex(c) << "\"/>\n";
  }
  void disc(P c, float r, const Rgb& col) override {
    os << "<circle cx=\"" << c.x << "\" cy=\"" << c.y << "\" r=\"" << r << "\" fill=\"" << hex(col) << "\"/>\n";
  }
  void text(P p, const std::string& s, const Rgb& c, Size size) override {
    // SVG places text by its baseline: about 0.8 of the line below the top.
    os << "<text x=\"" << p.x << "\" y=\"" << p.y + 0.8f * line_height(size) << "\" font-size=\"" << px(size)
       << "\" fill=\"" << hex(c) << "\">" << escape(s) << "</text>\n";
  }
  // DejaVu Sans advances average about 0.6 em over digits and lower case.
  float text_width(const std::string& s, Size size) override {
    size_t n = 0;
    for (unsigned char ch : s) n += (ch & 0xC0) != 0x80;  // UTF-8 code points
    return 0.6f * px(size) * float(n);
  }
  float line_height(Size size) override { return px(size); }

 private:
  static float px(Size s) { return s == Size::title ? 19.0f : 17.0f; }  // as the raster's fonts
};

}  // namespace

std::string plot_svg(const Plot& pl, int width, int height) {
  SvgCanvas cv;
  draw_plot(pl, width, height, cv);
  std::ostringstream os;
  os << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
     << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height << "\" viewBox=\"0 0 "
     << width << ' ' << height << "\" font-family=\"DejaVu Sans, Helvetica, Arial, sans-serif\">\n"
     << "<rect width=\"100%\" height=\"100%\" fill=\"#ffffff\"/>\n"
     << cv.os.str() << "</svg>\n";
  return os.str();
}

}  // namespace render
