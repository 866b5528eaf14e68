// Triangle surfaces, as organ geometry comes out of segmentation: readers for STL (ASCII and
// binary), OBJ (polygons fan-split) and PLY (ASCII and binary little-endian), one file a format in
// sim/mesh/io/, and the check a surface must pass before it is tetrahedralized.
// Shapes: V #V×3 (m, after the caller's unit scale), F #F×3 vertex indices (0-based).
// Invariant: malformed input throws InputError "<file>:<line>: expected …" (binary files: "<file>:
// byte N: …") and never returns a partial surface; counts are checked against the file size.
#pragma once
#include <string>

#include "sim/mesh/mesh.hpp"

namespace sim {

struct SurfaceMesh {
  MatX3 V;
  MatX3i F;
};

bool is_surface_file(const std::string& path);  // .stl, .obj or .ply (any case)
SurfaceMesh read_surface(const std::string& path);
// The reader `path`'s extension names, over the file's bytes (read_surface and the cached mesher).
SurfaceMesh parse_surface(const std::string& bytes, const std::string& path);
// Parsers over the file's bytes (used by read_surface and the fuzz targets); `name` prefixes errors.
SurfaceMesh parse_stl(const std::string& bytes, const std::string& name);
SurfaceMesh parse_obj(const std::string& text, const std::string& name);
SurfaceMesh parse_ply(const std::string& bytes, const std::string& name);

struct SurfaceReport {
  int vertices = 0, triangles = 0;  // after the repairs
  int welded = 0;                   // vertices merged into another within the weld tolerance
  int dropped = 0;                  // triangles dropped: two corners welded into one
  int flipped = 0;                  // triangles turned to agree with their neighbours
  int components = 0;               // closed shells
  int reversed = 0;                 // shells turned inside out (their volume was negative)
  double area = 0;                  // m²
  double volume = 0;                // m³, enclosed (the sum over shells)
};

// Repairs what is safe to repair — vertices within weld_rel × the bounding-box diagonal merged,
// triangles left with two equal corners dropped, each shell's triangles oriented alike and outward
// — and refuses the rest with one line naming the first offending triangle (0-based, in the
// file's order): an edge used once (not closed) or by more than two triangles (not manifold), a
// shell that cannot be oriented, a triangle of zero area, two triangles that cross (not sharing a
// vertex; coplanar overlaps are not detected).
SurfaceReport check_and_repair_surface(SurfaceMesh& s, const std::string& name, double weld_rel = 1e-9);

// Σ over triangles of the signed tetrahedron volume against the origin (m³; > 0 when outward).
double enclosed_volume(const SurfaceMesh& s);

// Writers (tests, the mesher's input): binary STL, and TetGen's .smesh (a piecewise-linear
// complex of triangles, 0-based).
std::string to_stl_binary(const SurfaceMesh& s);
std::string to_stl_ascii(const SurfaceMesh& s);
std::string to_smesh(const SurfaceMesh& s);

}  // namespace sim
