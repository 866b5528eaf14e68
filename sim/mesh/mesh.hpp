// Tetrahedral mesh: validation on load and the immutable data derived from it once.
// In: V #V×3 (m), T #T×4 indices. Out: validated mesh (positively oriented tets), boundary
// faces with outward orientation, edge adjacency (CSR, sorted), rest volumes, Dm⁻¹, masses.
// Invariants: every tet has volume > vol_eps (relative to the mean edge length cubed).
#pragma once
#include <array>
#include <span>

#include "sim/base/types.hpp"

namespace sim {

struct TetMesh {
  MatX3 V;   // #V×3 vertex positions (m)
  MatX4i T;  // #T×4 vertex indices
};

// Vertex adjacency along mesh edges in compressed rows; neighbours sorted ascending.
struct Adjacency {
  std::vector<int> offsets;  // #V+1
  std::vector<int> nbrs;     // 2·#edges
  std::span<const int> of(int i) const {
    return {nbrs.data() + offsets[i], static_cast<size_t>(offsets[i + 1] - offsets[i])};
  }
  int num_vertices() const { return static_cast<int>(offsets.size()) - 1; }
};

struct ValidationReport {
  int reoriented_tets = 0;
  int removed_unreferenced_vertices = 0;
};

// Checks indices, repeated indices, finite coordinates and tet volumes; flips negatively
// oriented tets (counted) and drops vertices no tet uses. Throws InputError (prefixed with
// `source`) on anything else. vol_rel: a tet with |volume| ≤ vol_rel · ℓ³ (ℓ = mean edge
// length) is degenerate.
ValidationReport validate_mesh(TetMesh& mesh, const std::string& source, double vol_rel = 1e-9);

double mean_edge_length(const MatX3& V, const MatX4i& T);
// FNV-1a over the bits of V, then of T: names a mesh in run.json (a re-made run checks it).
uint64_t mesh_hash(const TetMesh& m);
double tet_signed_volume(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d);

// Boundary triangles (faces owned by one tet), oriented outward (counter-clockwise seen from
// outside) for positively oriented tets. Deterministic order.
MatX3i boundary_faces(const MatX4i& T);
Adjacency edge_adjacency(int num_vertices, const MatX4i& T);
// Area-weighted vertex normals of the surface F; zero rows for vertices not on F.
MatX3 vertex_normals(const MatX3& V, const MatX3i& F);
void vertex_normals(const MatX3& V, const MatX3i& F, MatX3& N);  // into N's storage (no allocation once sized)
// The six dihedral angles of a tet (radians).
std::array<double, 6> dihedral_angles(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d);

// Immutable rest data of a body (computed once from rest positions).
struct RestData {
  MatX3i faces;                    // boundary triangles
  std::vector<int> surface_verts;  // vertices on the boundary, ascending
  Adjacency adj;                   // edge adjacency
  std::vector<double> volume;      // #T rest volumes (m³)
  std::vector<Mat3> Dm_inv;        // #T inverse rest edge matrices
  // #T×4 rest shape-function gradients g_a (1/m): rows 1–3 of Dm⁻¹ for corners 1–3, g_0 = −Σ the others.
  std::vector<std::array<Vec3, 4>> grads;
  Eigen::VectorXd mass;     // #V lumped masses (kg)
  double mean_edge = 0;     // m
  double total_volume = 0;  // m³
};
RestData compute_rest_data(const TetMesh& mesh, double density);

struct MeshStats {
  int vertices = 0, tets = 0, boundary_faces = 0, reoriented_tets = 0;
  double volume = 0, min_dihedral_deg = 0, max_dihedral_deg = 0, mean_edge_length = 0;
  Vec3 bbox_min = Vec3::Zero(), bbox_max = Vec3::Zero();
};
MeshStats mesh_stats(const TetMesh& mesh);

}  // namespace sim
