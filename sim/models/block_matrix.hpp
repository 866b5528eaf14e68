// A symmetric block-sparse matrix of 3×3 blocks over a mesh's edge graph (block-CSR), its rows in
// a sweep order: the vertices by the colour of a greedy colouring of the edge graph, so no two
// rows of one colour couple (the SSOR sweeps run a colour's rows side by side).
// In: the edge adjacency. Out: the order, the pattern, zeroed blocks. Invariants: row r holds r and
// its edge neighbours' positions, ascending; blocks before diag[r] are L, after it U.
#pragma once
#include "sim/mesh/mesh.hpp"

namespace sim {

struct BlockMatrix {
  std::vector<int> order, rank;   // the vertex at each position; each vertex's position
  std::vector<int> colour_start;  // the first position of each colour, then #V
  std::vector<int> row, col;      // block-CSR over positions
  std::vector<int> diag;          // the slot of each row's diagonal block
  std::vector<int> mirror;        // mirror[k]: the slot of block (c, r) for block k = (r, c)
  std::vector<Mat3> blocks;

  BlockMatrix() = default;
  explicit BlockMatrix(const Adjacency& adj);
  int size() const { return static_cast<int>(order.size()); }
  // The slot of block (r, c), which must be in the pattern.
  int slot(int r, int c) const;
  // Rows [r0, r1): every block below the diagonal whose column's row was rebuilt (rebuilt[c])
  // becomes the transpose of its mirror (K_cr = K_rcᵀ, so the matrix is exactly symmetric).
  void mirror_lower(const std::vector<char>& rebuilt, int r0, int r1);
  // out = A·p over rows [r0, r1), vectors by position (3 doubles a row); avx: the AVX2 path,
  // bitwise the scalar one.
  void multiply(const double* p, double* out, int r0, int r1, bool avx) const;
};

}  // namespace sim
