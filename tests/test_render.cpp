// Rendering: PNG encode/decode, the tolerant image comparison, the golden images (visual
// regression, through the CLI exactly as users run it) and OSMesa vs EGL on the same frame.
// Update the goldens with `make goldens` (SOFTCONTACT_UPDATE_GOLDENS=1).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "cli_util.hpp"
#include "render/context.hpp"
#include "render/image.hpp"
#include "render/image_diff.hpp"
#include "render/plot.hpp"
#include "render/png_writer.hpp"
#include "render/renderer.hpp"
#include "render_test_util.hpp"
#include "sim/base/types.hpp"
#include "sim/io/scene.hpp"
#include "sim/snapshot.hpp"

using namespace render;
using nlohmann::json;
// GCC defines __SANITIZE_ADDRESS__ under -fsanitize=address; clang answers __has_feature.
#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define SOFTCONTACT_HAS_ASAN 1
#endif
#endif
#ifndef SOFTCONTACT_HAS_ASAN
#define SOFTCONTACT_HAS_ASAN 0
#endif

namespace fs = std::filesystem;

namespace {
const std::string kSrc = SOFTCONTACT_SOURCE_DIR;
const std::string kBin = SOFTCONTACT_BINARY_DIR;

Image gradient(int w, int h) {
  Image im;
  im.width = w, im.height = h;
  im.rgba.resize(size_t(w) * h * 4);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      uint8_t* p = im.px(x, y);
      p[0] = uint8_t(x * 255 / w), p[1] = uint8_t(y * 255 / h), p[2] = uint8_t((x ^ y) & 255), p[3] = 255;
    }
  return im;
}

int count_pixels(const Image& im, int r, int g, int b, int tol) {
  int n = 0;
  for (int y = 0; y < im.height; ++y)
    for (int x = 0; x < im.width; ++x) {
      const uint8_t* p = im.px(x, y);
      n += std::abs(p[0] - r) <= tol && std::abs(p[1] - g) <= tol && std::abs(p[2] - b) <= tol;
    }
  return n;
}
}  // namespace

TEST(Png, EncodeDecodeRoundTripAndAtomicWrite) {
  const Image a = gradient(97, 41);
  const Image b = decode_png(encode_png(a), "mem");
  ASSERT_EQ(b.width, 97);
  ASSERT_EQ(b.height, 41);
  EXPECT_EQ(a.rgba, b.rgba);
  const std::string dir = testing::TempDir() + "/png_atomic";
  fs::create_directories(dir);
  write_png(dir + "/x.png", a);
  EXPECT_EQ(read_png(dir + "/x.png").rgba, a.rgba);
  for (const auto& e : fs::directory_iterator(dir)) EXPECT_EQ(e.path().filename(), "x.png") << "a temp file was left";
  EXPECT_THROW(decode_png("not a png at all", "junk.png"), sim::InputError);
  EXPECT_THROW(read_png(dir + "/missing.png"), sim::InputError);
}

// The IHDR's colour type (byte 25 of the file): opaque images go out as RGB (2), any translucent
// pixel keeps RGBA (6); both decode to exactly the pixels encoded.
TEST(Png, OpaqueImagesAreWrittenAsRgbAndTranslucentOnesKeepTheirAlpha) {
  const Image opaque = gradient(64, 33);
  const std::string a = encode_png(opaque);
  ASSERT_GT(a.size(), 26u);
  EXPECT_EQ(static_cast<int>(static_cast<uint8_t>(a[25])), 2);
  EXPECT_EQ(decode_png(a, "opaque").rgba, opaque.rgba);
  Image translucent = opaque;
  translucent.px(63, 32)[3] = 254;  // the last pixel only
  const std::string b = encode_png(translucent);
  EXPECT_EQ(static_cast<int>(static_cast<uint8_t>(b[25])), 6);
  EXPECT_EQ(decode_png(b, "translucent").rgba, translucent.rgba);
}

// A dark disc on a light ground, anti-aliased by 8×8 supersampling, its centre at (cx, cy).
Image disc(int w, int h, double cx, double cy, double radius) {
  Image img;
  img.width = w, img.height = h;
  img.rgba.assign(static_cast<size_t>(w) * h * 4, 255);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      int in = 0;
      for (int sy = 0; sy < 8; ++sy)
        for (int sx = 0; sx < 8; ++sx) {
          const double px = x + (sx + 0.5) / 8 - cx, py = y + (sy + 0.5) / 8 - cy;
          in += px * px + py * py <= radius * radius;
        }
      const auto v = static_cast<uint8_t>(std::lround(235 - (235 - 60) * in / 64.0));
      img.px(x, y)[0] = v, img.px(x, y)[1] = v, img.px(x, y)[2] = static_cast<uint8_t>(v / 2 + 100);
    }
  return img;
}

TEST(Diff, ForgivesAntialiasedEdgesButNotOnePixelOfColour) {
  const Image a = disc(120, 90, 60.0, 45.0, 25.0);
  DiffOptions o;
  EXPECT_TRUE(compare_images(a, a, o).match);
  EXPECT_EQ(compare_images(a, a, o).differing, 0);
  // The same disc a third of a pixel over: only its anti-aliased rim changes, and it is forgiven —
  // by the detector (counted, the pair differs).
  const Image b = disc(120, 90, 60.33, 45.2, 25.0);
  DiffResult r = compare_images(a, b, o);
  EXPECT_TRUE(r.match) << r.differing << " differ, " << r.antialiased << " anti-aliased";
  EXPECT_GT(r.antialiased, 20);
  o.detect_antialiasing = false;
  r = compare_images(a, b, o);
  EXPECT_FALSE(r.match);
  EXPECT_GT(r.differing, 20);
  o.detect_antialiasing = true;
  // The same pair through `softcontact diff`: exit 0 at its defaults, 1 counting anti-aliasing.
  const std::string dir = testing::TempDir() + "/diff_aa";
  fs::create_directories(dir);
  write_png(dir + "/a.png", a);
  write_png(dir + "/b.png", b);
  CliResult cr = cli("diff " + dir + "/a.png " + dir + "/b.png", dir + "/d");
  EXPECT_EQ(cr.code, 0) << cr.out << cr.err;
  cr = cli("diff " + dir + "/a.png " + dir + "/b.png --count-antialiasing", dir + "/d_aa");
  EXPECT_EQ(cr.code, 1) << cr.out << cr.err;
  // One red contact point of one pixel inside the disc differs at the defaults (any pixel fails);
  // --max-pixels 1 forgives it on purpose.
  Image c = a;
  c.px(60, 45)[0] = 230, c.px(60, 45)[1] = 20, c.px(60, 45)[2] = 20;
  Image diff;
  r = compare_images(a, c, o, &diff);
  EXPECT_FALSE(r.match);
  EXPECT_EQ(r.differing, 1);
  EXPECT_EQ(diff.px(60, 45)[0], 255);
  EXPECT_EQ(diff.px(60, 45)[1], 0);
  o.max_pixels = 1;
  EXPECT_TRUE(compare_images(a, c, o).match);
  o.max_pixels = 0;
  // A faint change below the threshold (YIQ distance 0.1 of black-to-white) is not a difference.
  Image faint = a;
  faint.px(10, 10)[0] = static_cast<uint8_t>(faint.px(10, 10)[0] - 6);
  EXPECT_TRUE(compare_images(a, faint, o).match);
  // A solid 20×20 block of another colour: 400 pixels, none of them an edge.
  Image d = a;
  for (int y = 5; y < 25; ++y)
    for (int x = 90; x < 110; ++x) d.px(x, y)[0] = 40, d.px(x, y)[1] = 40, d.px(x, y)[2] = 200;
  r = compare_images(a, d, o);
  EXPECT_EQ(r.differing, 400);
  o.max_fraction = 400.0 / (120 * 90);
  EXPECT_TRUE(compare_images(a, d, o).match);
  EXPECT_FALSE(compare_images(a, disc(10, 10, 5, 5, 2), o).same_size);
}

// The frame sequence's buffers: PngWriter writes every frame (each file decodes to the image
// pushed), hands written images back through spare() (at most capacity + 1), and an I/O error
// reaches the caller at finish() and at every push after it.
TEST(PngWriter, WritesEveryFrameAndHandsBackWrittenBuffers) {
  const std::string dir = testing::TempDir() + "/png_writer";
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::vector<Image> sent;
  {
    PngWriter w(4);
    EXPECT_TRUE(w.spare().rgba.empty());  // nothing written yet
    for (int k = 0; k < 7; ++k) {
      Image im = gradient(40 + k, 30);
      im.px(0, 0)[0] = uint8_t(k);
      sent.push_back(im);
      w.push(dir + "/f" + std::to_string(k) + ".png", std::move(im));
    }
    w.finish();
    EXPECT_EQ(w.frames_written(), 7);
    int spares = 0;
    for (Image s = w.spare(); !s.rgba.empty(); s = w.spare()) {
      EXPECT_EQ(s.rgba.size(), size_t(s.width) * s.height * 4);
      ++spares;
    }
    EXPECT_EQ(spares, 5);
  }
  for (int k = 0; k < 7; ++k) EXPECT_EQ(read_png(dir + "/f" + std::to_string(k) + ".png").rgba, sent[k].rgba) << k;
  PngWriter bad(2);
  bad.push(dir + "/no_such_folder/f.png", gradient(8, 8));
  EXPECT_THROW(bad.finish(), std::runtime_error);
  EXPECT_THROW(bad.push(dir + "/f.png", gradient(8, 8)), std::runtime_error);
}

// render_into gives render()'s image whatever the reused image held: a stale one of another size,
// or one of the same size full of other pixels (its storage then kept, not reallocated).
TEST(Renderer, RenderIntoAReusedImageGivesTheSameImage) {
  const sim::FrameSnapshot snap = testutil::fig4_snapshot(kSrc);
  auto ctx = create_context("osmesa");
  Renderer R(*ctx);
  RenderOptions o;
  o.width = 320, o.height = 180;
  Panel p;
  p.frame = &snap;
  p.camera = frame_all(snap, 35, 16.0 / 9);
  const Image fresh = R.render({p}, o);
  ASSERT_EQ(fresh.rgba.size(), size_t(320) * 180 * 4);
  const uint8_t* bg = fresh.px(0, 0);
  EXPECT_LT(count_pixels(fresh, bg[0], bg[1], bg[2], 8), 320 * 180 * 9 / 10) << "the bodies are not in view";
  Image reused = gradient(50, 70);
  R.render_into({p}, o, reused);
  EXPECT_EQ(reused.width, 320);
  EXPECT_EQ(reused.height, 180);
  EXPECT_EQ(reused.rgba, fresh.rgba);
  std::fill(reused.rgba.begin(), reused.rgba.end(), uint8_t(7));
  const uint8_t* storage = reused.rgba.data();
  R.render_into({p}, o, reused);
  EXPECT_EQ(reused.rgba.data(), storage);
  EXPECT_EQ(reused.rgba, fresh.rgba);
}

TEST(Context, UnknownBackendIsAClearError) {
  try {
    create_context("vulkan");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("expected 'osmesa' or 'egl'"), std::string::npos);
  }
}

// Golden frames: each is a CLI run; the chosen frame is compared with screenshots/<name>.png.
struct Golden {
  std::string name, command, frame;
};
const std::vector<Golden>& goldens() {
  static const std::vector<Golden> g = {
      {"fig6_kidney_probe_f0014_hud", "run " + kSrc + "/scenes/fig6_kidney_probe.json --frames 15", "frame_00014.png"},
      {"fig6_kidney_probe_f0014_nohud", "run " + kSrc + "/scenes/fig6_kidney_probe.json --frames 15 --no-hud",
       "frame_00014.png"},
      {"fig4_compare_f0003_hud", "compare " + kSrc + "/scenes/fig4_two_tumours.json --frames 4", "frame_00003.png"},
  };
  return g;
}

Image render_golden(const Golden& g, const std::string& backend) {
  const std::string out = kBin + "/golden_runs/" + g.name + "_" + backend;
  fs::remove_all(out);
  fs::create_directories(kBin + "/golden_runs");
  // Under ASan: Mesa's EGL driver is dlopened and unloaded before exit, so LeakSanitizer cannot
  // attribute (or suppress) its process-lifetime allocations; leak checking of the renderer's own
  // code runs on the OSMesa path, which shares it.
#if defined(__SANITIZE_ADDRESS__) || SOFTCONTACT_HAS_ASAN
  const std::string env = backend == "egl" ? "ASAN_OPTIONS=detect_leaks=0 " : "";
#else
  const std::string env;
#endif
  const CliResult r = cli_env(env, g.command + " --quiet --backend " + backend + " --out '" + out + "'", out);
  EXPECT_EQ(r.code, 0) << r.err;
  return read_png(out + "/" + g.frame);
}

void check_against_golden(const Golden& g, const std::string& backend) {
  const std::string path = kSrc + "/screenshots/" + g.name + ".png";
  const Image actual = render_golden(g, backend);
  if (std::getenv("SOFTCONTACT_UPDATE_GOLDENS") && backend == "osmesa") {
    write_png(path, actual);
    std::printf("updated %s\n", path.c_str());
    return;
  }
  ASSERT_TRUE(fs::exists(path)) << path << " is missing: run `make goldens`";
  const Image golden = read_png(path);
  Image diff;
  // The CLI's defaults (any pixel beyond pixelmatch's threshold fails) but for 0.01 % of the
  // pixels: room for llvmpipe's code paths on other CPUs, below the smallest regression measured
  // (docs/validation.md, "Visual regression").
  DiffOptions o;
  o.max_fraction = 1e-4;
  const DiffResult r = compare_images(golden, actual, o, &diff);
  if (!r.match) {
    const std::string dir = kBin + "/golden_failures";
    fs::create_directories(dir);
    write_png(dir + "/" + g.name + "_" + backend + "_actual.png", actual);
    if (r.same_size) write_png(dir + "/" + g.name + "_" + backend + "_diff.png", diff);
    ADD_FAILURE() << g.name << " (" << backend << "): " << r.differing << " pixels differ (" << 100 * r.fraction
                  << "%), largest colour distance " << r.max_delta << "; actual and diff images in " << dir;
  }
}

TEST(Goldens, OsMesaFramesMatchTheGoldens) {
  for (const auto& g : goldens()) check_against_golden(g, "osmesa");
}

TEST(Goldens, EglRendersTheSameFramesAsOsMesa) {
  if (!backend_compiled("egl")) GTEST_SKIP() << "EGL was not found at build time";
  check_against_golden(goldens()[0], "egl");
}

TEST(Goldens, TheDemoFrameShowsWhatThePaperShows) {
  // Semantic check of the HUD-less kidney frame: the kidney's rose grey, the yellow probe,
  // red colliding and blue stage-4 points are all there.
  const Image im = render_golden(goldens()[1], "osmesa");
  EXPECT_GT(count_pixels(im, 170, 145, 150, 40), 20000) << "kidney";
  EXPECT_GT(count_pixels(im, 190, 165, 70, 45), 1500) << "yellow probe (translucent over the tissue)";
  EXPECT_GT(count_pixels(im, 30, 60, 230, 60), 100) << "blue stage-4 points";
}

namespace {
// Pixels of the colliding colour: saturated red, as the point shader draws it (lit or flat).
int colliding_pixels(const Image& im) {
  int n = 0;
  for (int y = 0; y < im.height; ++y)
    for (int x = 0; x < im.width; ++x) {
      const uint8_t* p = im.px(x, y);
      n += p[0] > 110 && p[1] < 70 && p[2] < 70 && p[0] > 2 * p[1];
    }
  return n;
}

// forces.csv: the colliding-set size at the end of each frame (its last step's row).
std::map<int, int> colliding_per_frame(const std::string& csv) {
  std::istringstream in(slurp(csv));
  std::string line;
  std::getline(in, line);
  std::vector<std::string> head;
  for (std::istringstream h(line); std::getline(h, line, ',');) head.push_back(line);
  const auto col = [&](const std::string& n) { return std::find(head.begin(), head.end(), n) - head.begin(); };
  const size_t c_frame = col("frame"), c_n = col("n_colliding");
  EXPECT_LT(c_frame, head.size()) << csv << ": no frame column";
  std::map<int, int> r;
  while (std::getline(in, line)) {
    std::vector<std::string> v;
    for (std::istringstream l(line); std::getline(l, line, ',');) v.push_back(line);
    if (v.size() == head.size()) r[std::stoi(v[c_frame])] = std::stoi(v[c_n]);
  }
  return r;
}
}  // namespace

// The paper's figures are about the colliding points: in every frame of the shipped contact
// scenes that has some, they show (also under the probe and inside the tumours' interface) —
// at least 8 pixels of the colliding colour per colliding point (a drawn point has ~35) — and a
// frame without any has no such pixels.
TEST(Contact, EveryFrameWithCollidingPointsShowsThem) {
  struct Case {
    std::string scene, method;
    int frames;
  };
  for (const Case& c : {Case{"fig6_kidney_probe", "paper", 18}, Case{"fig4_two_tumours", "paper", 8},
                        Case{"fig4_two_tumours", "intersected", 8}}) {
    const std::string out = kBin + "/visible_" + c.scene + "_" + c.method;
    fs::remove_all(out);
    const CliResult r = cli("run " + kSrc + "/scenes/" + c.scene + ".json --no-hud -q --method " + c.method +
                                " --frames " + std::to_string(c.frames) + " --out '" + out + "'",
                            out);
    ASSERT_EQ(r.code, 0) << r.err;
    const std::map<int, int> n = colliding_per_frame(out + "/forces.csv");
    ASSERT_EQ(static_cast<int>(n.size()), c.frames);
    int with_contact = 0;
    for (const auto& [f, k] : n) {
      char name[32];
      std::snprintf(name, sizeof name, "/frame_%05d.png", f);
      const int px = colliding_pixels(read_png(out + name));
      if (k > 0) {
        ++with_contact;
        EXPECT_GE(px, 8 * k) << c.scene << " " << c.method << " frame " << f << ": " << k << " colliding points";
      } else {
        EXPECT_EQ(px, 0) << c.scene << " " << c.method << " frame " << f << ": no colliding point";
      }
    }
    EXPECT_GT(with_contact, 3) << c.scene << ": the run should show contact";
  }
}

// --sheet: chosen frames (rows) × methods (columns), 480 px cells at the scene's aspect ratio;
// with --no-images the sheet is the only image written.
TEST(Sheet, CompareSheetIsFramesByMethods) {
  const std::string out = fresh_dir("render", "sheet");
  fs::create_directories(out);
  CliResult r =
      cli("compare " + kSrc + "/scenes/fig4_two_tumours.json --methods paper,intersected --frames 6 --no-images " +
              "-q --sheet " + out + "/sheet.png --sheet-frames 5,0,2 --out " + out + "/run",
          out);
  ASSERT_EQ(r.code, 0) << r.err;
  const Image im = read_png(out + "/sheet.png");
  EXPECT_EQ(im.width, 2 * 480);
  EXPECT_EQ(im.height, 3 * 270);
  EXPECT_FALSE(fs::exists(out + "/run/frame_00000.png"));
  const json j = json::parse(slurp(out + "/run/run.json"));
  EXPECT_EQ(j["sheet"]["frames"], json::array({0, 2, 5}));
  // Each cell differs from the others: rows are different times, columns different methods.
  auto cell = [&](int row, int col) {
    std::string px;
    for (int y = row * 270 + 40; y < (row + 1) * 270; ++y)
      px.append(reinterpret_cast<const char*>(im.px(col * 480, y)), 480 * 4);
    return px;
  };
  EXPECT_NE(cell(0, 0), cell(0, 1));
  EXPECT_NE(cell(0, 0), cell(2, 0));
  // The default: four frames spread over the run, first and last among them.
  r = cli("run " + kSrc + "/scenes/fig4_two_tumours.json --frames 10 --no-images -q --sheet " + out +
              "/one.png --out " + out + "/run1",
          out + "_1");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(json::parse(slurp(out + "/run1/run.json"))["sheet"]["frames"], json::array({0, 3, 6, 9}));
  EXPECT_EQ(read_png(out + "/one.png").height, 4 * 270);
}

// The offline plots as SVG: the same layout as the PNG, every series a polyline, labels as text.
TEST(Plot, SvgHasTheSeriesTheLabelsAndEscapedText) {
  Plot pl;
  pl.title = "|F| <per step> & more";
  pl.xlabel = "t (s)";
  pl.ylabel = "|F| (N)";
  Plot::Series a;
  a.name = "paper";
  a.color = {0.85f, 0.1f, 0.1f};
  a.x = {0, 1, 2};
  a.y = {0, 0.5, 0.2};
  a.markers = true;
  a.labels = {"", "peak", ""};
  pl.series.push_back(a);
  a.name = "linear";
  a.markers = false;
  a.labels.clear();
  pl.series.push_back(a);
  const std::string svg = plot_svg(pl, 800, 500);
  EXPECT_EQ(svg.rfind("<?xml", 0), 0u);
  EXPECT_NE(svg.find("width=\"800\" height=\"500\""), std::string::npos);
  EXPECT_NE(svg.find("|F| &lt;per step&gt; &amp; more"), std::string::npos);
  EXPECT_EQ(svg.find("<per step>"), std::string::npos);
  auto count = [&](const std::string& k) {
    size_t n = 0;
    for (size_t p = svg.find(k); p != std::string::npos; p = svg.find(k, p + 1)) ++n;
    return n;
  };
  EXPECT_EQ(count("<polyline"), 2u);
  EXPECT_EQ(count("<circle"), 3u + 1u);  // the markers and the legend's swatch
  EXPECT_NE(svg.find(">peak</text>"), std::string::npos);
  EXPECT_NE(svg.find(">t (s)</text>"), std::string::npos);
  EXPECT_NE(svg.find("stroke=\"#d91a1a\""), std::string::npos);
  EXPECT_EQ(svg.substr(svg.size() - 7), "</svg>\n");
}
