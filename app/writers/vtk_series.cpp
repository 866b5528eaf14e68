#include "vtk_series.hpp"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <sstream>

#include "sim/io/atomic_file.hpp"

namespace app {

namespace fs = std::filesystem;

namespace {

// Raw appended data: each array is a UInt64 byte count, then its bytes; offsets count from the '_'.
class Appended {
 public:
  template <class T>
  size_t add(const T* data, size_t n) {
    const size_t off = bytes_.size();
    const uint64_t nb = n * sizeof(T);
    bytes_.append(reinterpret_cast<const char*>(&nb), sizeof nb);
    if (nb) bytes_.append(reinterpret_cast<const char*>(data), nb);
    return off;
  }
  const std::string& bytes() const { return bytes_; }

 private:
  std::string bytes_;
};

std::string array_tag(const char* type, const char* name, int comps, size_t offset) {
  std::ostringstream o;
  o << "        <DataArray type=\"" << type << "\"";
  if (name) o << " Name=\"" << name << "\"";
  if (comps > 1) o << " NumberOfComponents=\"" << comps << "\"";
  o << " format=\"appended\" offset=\"" << offset << "\"/>\n";
  return o.str();
}

std::vector<uint8_t> flags(const std::vector<int>& idx, size_t n) {
  std::vector<uint8_t> f(n, 0);
  for (int i : idx)
    if (i >= 0 && static_cast<size_t>(i) < n) f[i] = 1;
  return f;
}

std::string time_field(double t) {
  char b[160];
  std::snprintf(b, sizeof b,
                "    <FieldData>\n      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" "
                "format=\"ascii\">%.17g</DataArray>\n    </FieldData>\n",
                t);
  return b;
}

// An unstructured grid of one cell type: points (#P×3), connectivity (cells × per), point data.
std::string vtu(const sim::MatX3& P, const std::vector<int64_t>& conn, int per, uint8_t type, double t,
                const std::vector<std::pair<const char*, std::vector<uint8_t>>>& u8,
                const std::vector<std::pair<const char*, const sim::MatX3*>>& vec3) {
  const size_t np = static_cast<size_t>(P.rows()), nc = conn.size() / per;
  Appended a;
  std::string pd;
  for (const auto& [name, f] : u8) pd += array_tag("UInt8", name, 1, a.add(f.data(), f.size()));
  const std::vector<double> zeros(np * 3, 0.0);
  for (const auto& [name, m] : vec3) {
    const bool have = m && static_cast<size_t>(m->rows()) == np;
    pd += array_tag("Float64", name, 3, a.add(have ? m->data() : zeros.data(), np * 3));
  }
  const std::string pts = array_tag("Float64", nullptr, 3, a.add(P.data(), np * 3));
  std::vector<int64_t> offs(nc);
  for (size_t c = 0; c < nc; ++c) offs[c] = static_cast<int64_t>((c + 1) * per);
  const std::vector<uint8_t> types(nc, type);
  std::string cells = array_tag("Int64", "connectivity", 1, a.add(conn.data(), conn.size()));
  cells += array_tag("Int64", "offsets", 1, a.add(offs.data(), offs.size()));
  cells += array_tag("UInt8", "types", 1, a.add(types.data(), types.size()));
  std::ostringstream o;
  o << "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" "
       "header_type=\"UInt64\">\n  <UnstructuredGrid>\n"
    << time_field(t) << "    <Piece NumberOfPoints=\"" << np << "\" NumberOfCells=\"" << nc << "\">\n"
    << "      <PointData>\n"
    << pd << "      </PointData>\n      <Points>\n"
    << pts << "      </Points>\n      <Cells>\n"
    << cells << "      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n  <AppendedData encoding=\"raw\">\n   _";
  std::string s = o.str();
  s += a.bytes();
  s += "\n  </AppendedData>\n</VTKFile>\n";
  return s;
}

std::string xml_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '&') o += "&amp;";
    else if (c == '<') o += "&lt;";
    else if (c == '>') o += "&gt;";
    else if (c == '"') o += "&quot;";
    else o += c;
  }
  return o;
}

}  // namespace

std::string vtu_tets(const sim::BodySnapshot& b, const sim::MatX4i& T, const sim::MatX3& displacement, double t) {
  const sim::MatX3& x = b.x;
  const sim::MatX3& force = b.force;
  const std::vector<int>&colliding = b.colliding, &border = b.border, &stage4 = b.stage4;
  std::vector<int64_t> conn(T.data(), T.data() + T.size());
  const size_t n = static_cast<size_t>(x.rows());
  return vtu(x, conn, 4, 10 /* VTK_TETRA */, t,
             {{"colliding", flags(colliding, n)}, {"border", flags(border, n)}, {"stage4", flags(stage4, n)}},
             {{"force", &force}, {"displacement", &displacement}});
}

std::string vtu_sphere(const sim::Vec3& c, double r, double t) {
  const int nt = 16, np = 32;  // latitude bands, longitudes
  sim::MatX3 P((nt - 1) * np + 2, 3);
  P.row(0) = (c + sim::Vec3(0, 0, r)).transpose();
  for (int i = 1; i < nt; ++i)
    for (int j = 0; j < np; ++j) {
      const double th = M_PI * i / nt, ph = 2 * M_PI * j / np;
      P.row(1 + (i - 1) * np + j) =
          (c + r * sim::Vec3(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th))).transpose();
    }
  const int south = static_cast<int>(P.rows()) - 1;
  P.row(south) = (c - sim::Vec3(0, 0, r)).transpose();
  auto at = [&](int i, int j) { return 1 + (i - 1) * np + (j % np); };
  std::vector<int64_t> conn;
  for (int j = 0; j < np; ++j) conn.insert(conn.end(), {0, at(1, j), at(1, j + 1)});
  for (int i = 1; i + 1 < nt; ++i)
    for (int j = 0; j < np; ++j)
      conn.insert(conn.end(), {at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j), at(i + 1, j + 1), at(i, j + 1)});
  for (int j = 0; j < np; ++j) conn.insert(conn.end(), {south, at(nt - 1, j + 1), at(nt - 1, j)});
  return vtu(P, conn, 3, 5 /* VTK_TRIANGLE */, t, {}, {});
}

VtkSeries::VtkSeries(std::string dir, const sim::Scene& scene) : dir_(std::move(dir)) {
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (!fs::is_directory(dir_)) throw std::runtime_error("--vtk " + dir_ + ": cannot create the folder");
  for (const auto& b : scene.bodies) {
    rest_.push_back(b.mesh);
    names_.push_back(b.name);
  }
  pvd_ = (fs::path(dir_) / "series.pvd").string();
}

void VtkSeries::write_frame(int frame, sim::FrameSnapshot snap) {
  worker_.push([this, frame, snap = std::move(snap)] { write_now(frame, snap); });
}

void VtkSeries::write_now(int frame, const sim::FrameSnapshot& snap) {
  char num[16];
  if (frame < 0) std::snprintf(num, sizeof num, "start");  // t = 0, before the first frame
  else std::snprintf(num, sizeof num, "%05d", frame);
  char ts[32];
  std::snprintf(ts, sizeof ts, "%.12g", snap.t);  // 0.033, not the sum of steps' 0.033000000000000022
  for (size_t i = 0; i < snap.bodies.size() && i < rest_.size(); ++i) {
    const auto& b = snap.bodies[i];
    const sim::MatX3 u = b.x - rest_[i].V;
    const std::string file = names_[i] + "_" + num + ".vtu";
    sim::write_file_atomic((fs::path(dir_) / file).string(),
                           vtu_tets(b, rest_[i].T, u, snap.t));
    collection_ += "    <DataSet timestep=\"" + std::string(ts) + "\" part=\"" + std::to_string(i) + "\" name=\"" +
                   xml_escape(names_[i]) + "\" file=\"" + xml_escape(file) + "\"/>\n";
  }
  if (snap.has_probe) {
    const std::string file = std::string("probe_") + num + ".vtu";
    sim::write_file_atomic((fs::path(dir_) / file).string(), vtu_sphere(snap.probe_center, snap.probe_radius, snap.t));
    collection_ += "    <DataSet timestep=\"" + std::string(ts) + "\" part=\"" + std::to_string(rest_.size()) +
                   "\" name=\"probe\" file=\"" + file + "\"/>\n";
  }
  sim::write_file_atomic(
      pvd_, "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n  <Collection>\n" + collection_ +
                "  </Collection>\n</VTKFile>\n");
}

}  // namespace app
