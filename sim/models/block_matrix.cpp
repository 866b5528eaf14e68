#include "sim/models/block_matrix.hpp"

#include <algorithm>
#include <numeric>

#include "sim/models/block_kernels_avx2.hpp"
#include "sim/models/block_kernels_scalar.hpp"

namespace sim {
namespace {

template <class B>
SIM_INLINE void multiply_rows(const BlockMatrix& A, const double* p, double* out, int i0, int i1) {
  for (int i = i0; i < i1; ++i) {
    typename B::V acc = B::zero();
    for (int k = A.row[i]; k < A.row[i + 1]; ++k) B::add(acc, B::mul(A.blocks[k], p + 3 * A.col[k]));
    B::store(acc, out + 3 * i);
  }
}
SIM_AVX2_FN void multiply_rows_avx(const BlockMatrix& A, const double* p, double* out, int i0, int i1) {
  multiply_rows<AvxBlocks>(A, p, out, i0, i1);
}

}  // namespace

BlockMatrix::BlockMatrix(const Adjacency& adj) {
  const int nv = adj.num_vertices();
  // The greedy colouring: the lowest colour no earlier neighbour has, in index order; vertices by
  // colour, index ascending within a colour.
  std::vector<int> colour(nv, -1);
  std::vector<char> used;
  for (int i = 0; i < nv; ++i) {
    const auto& nb = adj.of(i);
    used.assign(nb.size() + 1, 0);
    for (int j : nb)
      if (colour[j] >= 0 && colour[j] < static_cast<int>(used.size())) used[colour[j]] = 1;
    int c = 0;
    while (used[c]) ++c;
    colour[i] = c;
  }
  order.resize(nv);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return colour[a] < colour[b]; });
  rank.resize(nv);
  for (int r = 0; r < nv; ++r) rank[order[r]] = r;
  colour_start.assign(1, 0);
  for (int r = 0; r < nv; ++r)
    if (r > 0 && colour[order[r]] != colour[order[r - 1]]) colour_start.push_back(r);
  colour_start.push_back(nv);
  // The pattern: row r holds r and its edge neighbours' positions, ascending.
  row.assign(nv + 1, 0);
  for (int r = 0; r < nv; ++r) row[r + 1] = row[r] + 1 + static_cast<int>(adj.of(order[r]).size());
  col.resize(row[nv]);
  diag.resize(nv);
  for (int r = 0; r < nv; ++r) {
    int k = row[r];
    col[k++] = r;
    for (int j : adj.of(order[r])) col[k++] = rank[j];
    std::sort(col.begin() + row[r], col.begin() + row[r + 1]);
    diag[r] = static_cast<int>(std::find(col.begin() + row[r], col.begin() + row[r + 1], r) - col.begin());
  }
  mirror.resize(col.size());
  for (int r = 0; r < nv; ++r)
    for (int k = row[r]; k < row[r + 1]; ++k) mirror[k] = slot(col[k], r);
  blocks.resize(col.size());
}

int BlockMatrix::slot(int r, int c) const {
  int k = row[r];
  while (col[k] != c) ++k;
  return k;
}

void BlockMatrix::mirror_lower(const std::vector<char>& rebuilt, int r0, int r1) {
  for (int r = r0; r < r1; ++r)
    for (int k = row[r]; k < diag[r]; ++k)
      if (rebuilt[col[k]]) blocks[k] = blocks[mirror[k]].transpose();
}

void BlockMatrix::multiply(const double* p, double* out, int r0, int r1, bool avx) const {
  if (avx) multiply_rows_avx(*this, p, out, r0, r1);
  else multiply_rows<ScalarBlocks>(*this, p, out, r0, r1);
}

}  // namespace sim
