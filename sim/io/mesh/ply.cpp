// PLY: ASCII and binary little-endian (big-endian refused with its name). The vertex element's
// x, y, z and the face element's vertex_indices (or vertex_index) list are read, polygons
// fan-split; every other property and element is skipped by its declared type.
#include <cstdint>
#include <cstring>
#include <sstream>

#include "sim/io/mesh/tokens.hpp"
#include "sim/io/surface.hpp"
#include "sim/io/surface_build.hpp"

namespace sim {

using namespace mesh_io;

namespace {

enum class Type { i8, u8, i16, u16, i32, u32, f32, f64 };

struct Property {
  std::string name;
  Type type = Type::f32;
  bool list = false;
  Type count_type = Type::u8;
};

struct Element {
  std::string name;
  long long count = 0;
  std::vector<Property> props;
};

int type_size(Type t) {
  switch (t) {
    case Type::i8:
    case Type::u8: return 1;
    case Type::i16:
    case Type::u16: return 2;
    case Type::i32:
    case Type::u32:
    case Type::f32: return 4;
    case Type::f64: return 8;
  }
  return 1;
}

bool parse_type(const std::string& s, Type& t) {
  static const std::pair<const char*, Type> names[] = {
      {"char", Type::i8},   {"int8", Type::i8},     {"uchar", Type::u8},   {"uint8", Type::u8},
      {"short", Type::i16}, {"int16", Type::i16},   {"ushort", Type::u16}, {"uint16", Type::u16},
      {"int", Type::i32},   {"int32", Type::i32},   {"uint", Type::u32},   {"uint32", Type::u32},
      {"float", Type::f32}, {"float32", Type::f32}, {"double", Type::f64}, {"float64", Type::f64}};
  for (auto& [n, ty] : names)
    if (s == n) return t = ty, true;
  return false;
}

// Values of the body, in order: ASCII tokens or little-endian bytes.
// A little-endian value of type T from its bytes (the file's order is the machine's: x86-64).
template <class T>
double load(const unsigned char* c) {
  T x;
  std::memcpy(&x, c, sizeof x);
  return static_cast<double>(x);
}

class Body {
 public:
  Body(const std::string& b, size_t start, bool binary, const std::string& name, int header_lines)
      : b_(b), pos_(start), binary_(binary), name_(name), tk_(text_, name) {
    // tk_ reads text_ by reference: the body with the header's line count in front, so that
    // its errors give the file's line numbers.
    if (!binary) text_ = std::string(header_lines, '\n') + b.substr(start);
  }
  [[noreturn]] void fail(const std::string& what) {
    if (!binary_) tk_.fail(what);
    throw InputError(name_ + ": byte " + std::to_string(pos_) + ": expected " + what);
  }
  double value(Type t, const char* what) {
    if (!binary_) {
      if (t == Type::f32 || t == Type::f64) return tk_.real(what);
      return static_cast<double>(tk_.integer(what));
    }
    const int n = type_size(t);
    if (pos_ + n > b_.size()) fail(std::string(what) + ", found end of file");
    unsigned char c[8];
    std::memcpy(c, b_.data() + pos_, n);
    double v = 0;
    switch (t) {
      case Type::i8: v = load<int8_t>(c); break;
      case Type::u8: v = load<uint8_t>(c); break;
      case Type::i16: v = load<int16_t>(c); break;
      case Type::u16: v = load<uint16_t>(c); break;
      case Type::i32: v = load<int32_t>(c); break;
      case Type::u32: v = load<uint32_t>(c); break;
      case Type::f32: v = load<float>(c); break;
      case Type::f64: v = load<double>(c); break;
    }
    if ((t == Type::f32 || t == Type::f64) && (!std::isfinite(v) || std::abs(v) > kMaxCoordinate))
      fail(std::string(what) + " (a finite number of magnitude <= 1e9)");
    pos_ += n;
    return v;
  }

 private:
  const std::string& b_;
  size_t pos_;
  bool binary_;
  std::string name_;
  std::string text_;
  Tokens tk_;
};

}  // namespace

namespace {

// The header: the format and each element with its properties, and where the body starts.
struct Header {
  bool binary = false;
  std::vector<Element> elems;
  size_t body = 0;  // byte offset of the body
  int lines = 0;    // the header's lines, end_header's included
};

Header read_header(const std::string& b, const std::string& name) {
  Header h;
  const size_t end = b.find("end_header");
  if (b.compare(0, 3, "ply") != 0 || end == std::string::npos)
    throw InputError(name + ":1: expected a PLY header ('ply' … 'end_header')");
  size_t body = b.find('\n', end);
  body = body == std::string::npos ? b.size() : body + 1;
  h.body = body;
  bool& binary = h.binary;
  std::vector<Element>& elems = h.elems;
  std::istringstream hs(b.substr(0, end));
  std::string line;
  int ln = 0;
  auto fail = [&](const std::string& what) {
    throw InputError(name + ":" + std::to_string(ln) + ": expected " + what);
  };
  while (std::getline(hs, line)) {
    ++ln;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ls(line);
    std::string w;
    ls >> w;
    if (ln == 1) {
      if (w != "ply") fail("'ply'");
      continue;
    }
    if (w.empty() || w == "comment" || w == "obj_info") continue;
    if (w == "format") {
      std::string f, v;
      ls >> f >> v;
      if (f == "ascii") binary = false;
      else if (f == "binary_little_endian") binary = true;
      else fail("format ascii or binary_little_endian, found '" + f.substr(0, 32) + "'");
    } else if (w == "element") {
      Element e;
      ls >> e.name >> e.count;
      if (!ls || e.count < 0) fail("'element NAME COUNT'");
      if (e.count > static_cast<long long>(b.size() - body) + 1)
        fail("an element count that fits the file size, found " + std::to_string(e.count));
      elems.push_back(e);
    } else if (w == "property") {
      if (elems.empty()) fail("an 'element' line before 'property'");
      Property p;
      std::string t;
      ls >> t;
      if (t == "list") {
        std::string ct, it;
        ls >> ct >> it >> p.name;
        p.list = true;
        if (!parse_type(ct, p.count_type) || !parse_type(it, p.type)) fail("'property list COUNT_TYPE ITEM_TYPE NAME'");
      } else {
        ls >> p.name;
        if (!parse_type(t, p.type)) fail("a property type (char … double), found '" + t.substr(0, 32) + "'");
      }
      if (p.name.empty()) fail("a property name");
      elems.back().props.push_back(p);
    } else {
      fail("a header line (format, element, property, comment), found '" + w.substr(0, 32) + "'");
    }
  }
  h.lines = ln + 1;  // end_header's line
  return h;
}

}  // namespace

SurfaceMesh parse_ply(const std::string& b, const std::string& name) {
  const Header h = read_header(b, name);
  Body in(b, h.body, h.binary, name, h.lines);
  SurfaceBuilder sb;
  std::vector<int> poly;
  bool have_vertices = false;
  for (const Element& e : h.elems) {
    const bool vert = e.name == "vertex", face = e.name == "face";
    if (vert) {
      have_vertices = true;
      int found = 0;
      for (auto& p : e.props) found += !p.list && (p.name == "x" || p.name == "y" || p.name == "z");
      if (found != 3) throw InputError(name + ": expected the vertex element to have properties x, y and z");
    }
    if (face && !have_vertices) throw InputError(name + ": expected the vertex element before the face element");
    for (long long i = 0; i < e.count; ++i) {
      Vec3 p = Vec3::Zero();
      poly.clear();
      for (const Property& pr : e.props) {
        if (!pr.list) {
          const double v = in.value(pr.type, "a property value");
          if (vert && pr.name.size() == 1 && pr.name[0] >= 'x' && pr.name[0] <= 'z') p[pr.name[0] - 'x'] = v;
          continue;
        }
        const double n = in.value(pr.count_type, "a list length");
        if (n < 0 || n > 1e6) in.fail("a list length in [0, 1e6], found " + std::to_string(n));
        const bool corners = face && (pr.name == "vertex_indices" || pr.name == "vertex_index");
        for (int k = 0; k < static_cast<int>(n); ++k) {
          const double v = in.value(pr.type, "a list item");
          if (!corners) continue;
          if (v < 0 || v >= sb.vertices() || v != std::floor(v))
            in.fail("a vertex index in [0, " + std::to_string(sb.vertices() - 1) + "], found " + std::to_string(v));
          poly.push_back(static_cast<int>(v));
        }
        if (corners && poly.size() < 3) in.fail("a face of at least 3 corners, found " + std::to_string(poly.size()));
      }
      if (vert) sb.add_vertex(p);
      for (size_t k = 1; face && k + 1 < poly.size(); ++k) sb.triangle(poly[0], poly[k], poly[k + 1]);
    }
  }
  return sb.finish(name);
}

}  // namespace sim
