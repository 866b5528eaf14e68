#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "sim/contact/redistribute.hpp"
#include "sim/mesh/mesher.hpp"

using namespace sim;

namespace {
// Adjacency from an explicit edge list.
Adjacency graph(int n, std::vector<std::pair<int, int>> edges) {
  std::vector<std::vector<int>> l(n);
  for (auto [a, b] : edges) {
    l[a].push_back(b);
    l[b].push_back(a);
  }
  Adjacency adj;
  adj.offsets.push_back(0);
  for (auto& v : l) {
    std::sort(v.begin(), v.end());
    adj.nbrs.insert(adj.nbrs.end(), v.begin(), v.end());
    adj.offsets.push_back(static_cast<int>(adj.nbrs.size()));
  }
  return adj;
}
Vec3 total(const MatX3& F) { return F.colwise().sum().transpose(); }
}  // namespace

TEST(Stage3, PathGraphHandComputed) {
  // 0 — 1 — 2 — 3 on the x axis at 0, 1, 2, 4; colliding {0,1,2}, deepest is 1.
  Adjacency adj = graph(4, {{0, 1}, {1, 2}, {2, 3}});
  MatX3 X(4, 3);
  X << 0, 0, 0, 1, 0, 0, 2, 0, 0, 4, 0, 0;
  MatX3 F = MatX3::Zero(4, 3);
  F.row(0) << 1, 0, 0;
  F.row(1) << 2, 0, 0;
  F.row(2) << 0, 4, 0;
  RedistScratch s;
  std::vector<int> roots, border, reached;
  std::vector<int> col = {0, 1, 2};
  stage3({X, adj, col, {0.1, 0.3, 0.2}, 0.5, 1.0}, F, s, roots);
  ASSERT_EQ(roots, std::vector<int>{1});
  // The root keeps λ·F = (1,0,0) and passes (1,0,0) split equally (ω = 1 for both).
  EXPECT_TRUE(F.row(1).isApprox(Eigen::RowVector3d(1, 0, 0)));
  EXPECT_TRUE(F.row(0).isApprox(Eigen::RowVector3d(1.5, 0, 0)));
  EXPECT_TRUE(F.row(2).isApprox(Eigen::RowVector3d(0.5, 4, 0)));
  EXPECT_EQ(F.row(3).norm(), 0.0);  // stage 3 stays within the colliding points
  border_points(adj, col, s, border);
  EXPECT_EQ(border, std::vector<int>{2});
  stage4({X, adj, col, border, 0.5, 10, 1.0}, F, s, reached);
  EXPECT_EQ(reached, std::vector<int>{3});
  EXPECT_TRUE(F.row(3).isApprox(Eigen::RowVector3d(0.25, 2, 0)));
  EXPECT_TRUE(F.row(2).isApprox(Eigen::RowVector3d(0.25, 2, 0)));
  EXPECT_TRUE(total(F).isApprox(Vec3(3, 4, 0), 1e-14));
}

TEST(Stage3, InverseSquareWeights) {
  // Star: root 0 with colliding children at distance 1 and 2: ω = 1 and 1/4 → 0.8 / 0.2.
  Adjacency adj = graph(3, {{0, 1}, {0, 2}});
  MatX3 X(3, 3);
  X << 0, 0, 0, 1, 0, 0, 0, 2, 0;
  MatX3 F = MatX3::Zero(3, 3);
  F.row(0) << 0, 0, 10;
  RedistScratch s;
  std::vector<int> roots;
  stage3({X, adj, {0, 1, 2}, {0.5, 0.1, 0.1}, 0.2, 1.0}, F, s, roots);
  EXPECT_NEAR(F(0, 2), 2.0, 1e-12);
  EXPECT_NEAR(F(1, 2), 8.0 * 0.8, 1e-12);
  EXPECT_NEAR(F(2, 2), 8.0 * 0.2, 1e-12);
}

TEST(Stage3, OneRootPerRegionAndCoincidentPointsStayFinite) {
  // Two separate colliding regions {0,1} and {3,4}; 1 and 0 coincide (ω clamped).
  Adjacency adj = graph(5, {{0, 1}, {1, 2}, {2, 3}, {3, 4}});
  MatX3 X(5, 3);
  X << 0, 0, 0, 0, 0, 0, 1, 0, 0, 2, 0, 0, 3, 0, 0;
  MatX3 F = MatX3::Zero(5, 3);
  F.row(0) << 1, 1, 1;
  F.row(4) << 0, 2, 0;
  RedistScratch s;
  std::vector<int> roots;
  stage3({X, adj, {0, 1, 3, 4}, {0.2, 0.1, 0.1, 0.3}, 0.5, 1.0}, F, s, roots);
  EXPECT_EQ(roots, (std::vector<int>{0, 4}));
  EXPECT_TRUE(F.allFinite());
  EXPECT_TRUE(total(F).isApprox(Vec3(1, 3, 1), 1e-14));
}

TEST(Stage4, BudgetBoundsTheBluePointsAndConserves) {
  TetMesh m = grid_box(Vec3(0, 0, 0), Vec3(1, 1, 1), 6, 6, 6);
  RestData rd = compute_rest_data(m, 1.0);
  std::vector<int> col;
  for (int i = 0; i < m.V.rows(); ++i)
    if (m.V(i, 2) > 0.99) col.push_back(i);  // top layer collides
  MatX3 F = MatX3::Zero(m.V.rows(), 3);
  for (int v : col) F.row(v) << 0, 0, -1.0 - 0.01 * v;
  std::vector<double> depth(col.size());
  for (size_t k = 0; k < col.size(); ++k) depth[k] = 0.001 * double((col[k] * 7) % 13);
  const Vec3 before = total(F);
  RedistScratch s;
  std::vector<int> roots, border, reached;
  stage3({m.V, rd.adj, col, depth, 0.6, rd.mean_edge}, F, s, roots);
  EXPECT_EQ(roots.size(), 1u);
  border_points(rd.adj, col, s, border);
  EXPECT_EQ(border.size(), col.size());  // every top point touches the layer below
  for (double mu : {0.0, 0.1, 0.3, 1.0}) {
    MatX3 G = F;
    long long budget = stage4_budget(mu, static_cast<int>(m.V.rows()), static_cast<int>(col.size()));
    EXPECT_EQ(budget, std::max(0LL, static_cast<long long>(std::floor(mu * m.V.rows() - col.size()))));
    stage4({m.V, rd.adj, col, border, 0.6, budget, rd.mean_edge}, G, s, reached);
    EXPECT_LE(static_cast<long long>(reached.size()), budget);
    if (budget > 0) {
      EXPECT_EQ(static_cast<long long>(reached.size()), std::min<long long>(budget, m.V.rows() - col.size()));
    }
    for (int v : reached) EXPECT_LT(m.V(v, 2), 0.99);
    EXPECT_LT((total(G) - before).norm(), 1e-12 * before.norm());
  }
}

TEST(Stage34, LambdaOneLeavesForcesUntouchedAndRunsAreDeterministic) {
  TetMesh m = grid_box(Vec3(0, 0, 0), Vec3(1, 1, 1), 4, 4, 4);
  RestData rd = compute_rest_data(m, 1.0);
  std::vector<int> col;
  for (int i = 0; i < m.V.rows(); ++i)
    if (m.V(i, 0) + m.V(i, 2) > 1.6) col.push_back(i);
  MatX3 F0 = MatX3::Zero(m.V.rows(), 3);
  for (int v : col) F0.row(v) << 0.1 * v, -1, 0.5;
  std::vector<double> depth(col.size(), 0.1);
  RedistScratch s;
  std::vector<int> roots, border, reached;
  MatX3 F = F0;
  stage3({m.V, rd.adj, col, depth, 1.0, rd.mean_edge}, F, s, roots);
  border_points(rd.adj, col, s, border);
  stage4({m.V, rd.adj, col, border, 1.0, 100, rd.mean_edge}, F, s, reached);
  EXPECT_TRUE((F.array() == F0.array()).all());
  EXPECT_TRUE(reached.empty());
  MatX3 G1 = F0, G2 = F0;
  for (MatX3* G : {&G1, &G2}) {
    stage3({m.V, rd.adj, col, depth, 0.3, rd.mean_edge}, *G, s, roots);
    stage4({m.V, rd.adj, col, border, 0.3, 20, rd.mean_edge}, *G, s, reached);
  }
  EXPECT_TRUE((G1.array() == G2.array()).all());
  EXPECT_LT((total(G1) - total(F0)).norm(), 1e-12 * total(F0).norm());
}

// The share ramp (ResponseParams::share_ramp; sim/METHOD.md, Listing 1, 7.).
TEST(Stage3, ShareRampLeavesPointsDeeperThanItBitwiseAsPrinted) {
  TetMesh m = grid_box(Vec3(0, 0, 0), Vec3(1, 1, 1), 6, 6, 6);
  RestData rd = compute_rest_data(m, 1.0);
  std::vector<int> col;
  for (int i = 0; i < m.V.rows(); ++i)
    if (m.V(i, 2) > 0.6) col.push_back(i);  // the top layers: a region several rings deep
  MatX3 F0 = MatX3::Zero(m.V.rows(), 3);
  for (int v : col) F0.row(v) << 0.01 * v, -0.3, -1.0 - 0.02 * v;
  std::vector<double> depth(col.size());
  for (size_t k = 0; k < col.size(); ++k) depth[k] = 0.05 + 0.001 * double((col[k] * 7) % 13);
  RedistScratch s;
  std::vector<int> roots;
  MatX3 printed = F0, ramped = F0;
  stage3({m.V, rd.adj, col, depth, 0.4, rd.mean_edge}, printed, s, roots);
  stage3({m.V, rd.adj, col, depth, 0.4, rd.mean_edge, 0.05}, ramped, s, roots);  // every depth ≥ the ramp
  EXPECT_TRUE((printed.array() == ramped.array()).all());
  EXPECT_FALSE((printed.array() == F0.array()).all());  // stage 3 did redistribute
}

TEST(Stage3, ShareRampMakesAGrazingPointsJoiningContinuous) {
  // Root 0 (deep) with kids 1 (deep) and 2 at depth ε: 2 joining the colliding set should change
  // no force as ε → 0. As printed it takes half of what the root passes on at once.
  Adjacency adj = graph(3, {{0, 1}, {0, 2}});
  MatX3 X(3, 3);
  X << 0, 0, 0, 1, 0, 0, -1, 0, 0;
  MatX3 F0 = MatX3::Zero(3, 3);
  F0.row(0) << 0, 0, 10;
  F0.row(1) << 0, 0, 2;  // 2's own stage-2 force is 0 at depth 0
  const double ramp = 0.01;
  RedistScratch s;
  std::vector<int> roots;
  auto run = [&](bool joined, double eps, double ramp_depth) {
    MatX3 F = F0;
    if (joined) stage3({X, adj, {0, 1, 2}, {0.5, 0.3, eps}, 0.5, 1.0, ramp_depth}, F, s, roots);
    else stage3({X, adj, {0, 1}, {0.5, 0.3}, 0.5, 1.0, ramp_depth}, F, s, roots);
    return F;
  };
  const MatX3 out = run(false, 0, ramp);
  EXPECT_TRUE(out.isApprox(run(false, 0, 0), 1e-15));  // one kid, deeper than the ramp
  EXPECT_NEAR(out(0, 2), 5.0, 1e-12);
  EXPECT_NEAR(out(1, 2), 7.0, 1e-12);
  // As printed: 2.5 N moves to point 2 the step it joins.
  EXPECT_NEAR((run(true, 1e-9, 0) - out).cwiseAbs().maxCoeff(), 2.5, 1e-9);
  for (double eps : {0.0, 1e-12, 1e-9, 1e-6}) {
    const MatX3 in = run(true, eps, ramp);
    // Weights ω·s = 1 and s = ε/ramp: point 2 takes 5·s/(1 + s) of the root's 5 N, from point 1.
    const double sr = eps / ramp;
    EXPECT_LE((in - out).cwiseAbs().maxCoeff(), 5.0 * sr + 1e-12) << "ε = " << eps;
    EXPECT_NEAR(in(2, 2), 5.0 * sr / (1 + sr), 1e-12) << "ε = " << eps;
  }
  // A root whose only kid is joining: as printed the kid takes (1−λ)·10 = 5 N at once; ramped,
  // the root passes (1−λ)·s·10.
  for (double eps : {0.0, 1e-9, 0.005}) {
    MatX3 alone = F0, joined = F0;
    alone.row(1).setZero();
    joined.row(1).setZero();
    stage3({X, adj, {0}, {0.5}, 0.5, 1.0, ramp}, alone, s, roots);
    stage3({X, adj, {0, 2}, {0.5, eps}, 0.5, 1.0, ramp}, joined, s, roots);
    EXPECT_EQ(alone(0, 2), 10.0);
    EXPECT_NEAR(joined(2, 2), 5.0 * eps / ramp, 1e-12) << "ε = " << eps;
    EXPECT_NEAR(joined(0, 2), 10.0 - 5.0 * eps / ramp, 1e-12) << "ε = " << eps;
  }
  // Half-way up the ramp: ω·s weights (1 : 0.5) for a pass of (1−λ)·max s = 5 N.
  const MatX3 half = run(true, ramp / 2, ramp);
  EXPECT_NEAR(half(1, 2), 2 + 5.0 * (1 / 1.5), 1e-12);
  EXPECT_NEAR(half(2, 2), 5.0 * (0.5 / 1.5), 1e-12);
  EXPECT_NEAR(half.col(2).sum(), 12.0, 1e-12);
}

TEST(Stage3, ShareRampConservesTheTotalWithPointsAtZeroDepth) {
  TetMesh m = grid_box(Vec3(0, 0, 0), Vec3(1, 1, 1), 5, 5, 5);
  RestData rd = compute_rest_data(m, 1.0);
  std::vector<int> col;
  for (int i = 0; i < m.V.rows(); ++i)
    if (m.V(i, 2) > 0.5) col.push_back(i);
  MatX3 F = MatX3::Zero(m.V.rows(), 3);
  for (int v : col) F.row(v) << 0.2, -0.1 * v, -1.0;
  // Depths 0 (a third of the points), inside the ramp, and beyond it.
  std::vector<double> depth(col.size());
  for (size_t k = 0; k < col.size(); ++k) depth[k] = 0.02 * double(col[k] % 3);
  const Vec3 before = total(F);
  RedistScratch s;
  std::vector<int> roots;
  stage3({m.V, rd.adj, col, depth, 0.5, rd.mean_edge, 0.03}, F, s, roots);
  EXPECT_TRUE(F.allFinite());
  EXPECT_LT((total(F) - before).norm(), 1e-12 * before.norm());
}

// Listing 1's order, on a square 0–1, 0–2, 1–3, 2–3 rooted at 0 (the deepest): breadth first,
// point 3 is reached from 1 (the first of ring {1, 2}) and from no one else. A last-in-first-out
// order would reach it from 2; letting a point have several parents would pass 2's force to it
// too. Only 1 and 2 carry a force, so each outcome is a different F.
TEST(Stage3, EachPointReceivesOnceFromItsBreadthFirstParent) {
  const Adjacency adj = graph(4, {{0, 1}, {0, 2}, {1, 3}, {2, 3}});
  MatX3 X(4, 3);
  X << 0, 0, 0, 1, 0, 0, 0, 1.5, 0, 1, 1.5, 0;
  MatX3 F = MatX3::Zero(4, 3);
  F.row(1) << 1, 0, 0;
  F.row(2) << 0, 1, 0;
  const double lambda = 0.25;
  RedistScratch s;
  std::vector<int> roots;
  stage3({X, adj, {0, 1, 2, 3}, {0.4, 0.1, 0.2, 0.3}, lambda, 1.0}, F, s, roots);
  ASSERT_EQ(roots, std::vector<int>{0});
  EXPECT_EQ(F.row(0), Eigen::RowVector3d(0, 0, 0));           // the root had nothing to pass
  EXPECT_EQ(F.row(1), Eigen::RowVector3d(lambda, 0, 0));      // 1 passes (1 − λ) of its force …
  EXPECT_EQ(F.row(3), Eigen::RowVector3d(1 - lambda, 0, 0));  // … to 3, its only kid
  EXPECT_EQ(F.row(2), Eigen::RowVector3d(0, 1, 0));           // 2 reaches no one: 3 has its parent
}

// Listing 2's budget counts the points that receive, not the points popped: a border point with
// ten non-colliding neighbours and a budget of 3 gives exactly three receivers (popping once would
// admit all ten), the first three in the mesh's order.
TEST(Stage4, TheBudgetCountsReceiversNotPops) {
  std::vector<std::pair<int, int>> star;
  for (int j = 1; j <= 10; ++j) star.emplace_back(0, j);
  const Adjacency adj = graph(11, star);
  MatX3 X = MatX3::Zero(11, 3);
  for (int j = 1; j <= 10; ++j) X.row(j) << std::cos(0.6 * j), std::sin(0.6 * j), 0;
  MatX3 F = MatX3::Zero(11, 3);
  F.row(0) << 0, 0, -1;
  RedistScratch s;
  std::vector<int> border, reached;
  border_points(adj, {0}, s, border);
  ASSERT_EQ(border, std::vector<int>{0});
  stage4({X, adj, {0}, border, 0.5, 3, 1.0}, F, s, reached);
  EXPECT_EQ(reached, (std::vector<int>{1, 2, 3}));
  for (int j = 4; j <= 10; ++j) EXPECT_EQ(F.row(j).norm(), 0.0) << j;
  EXPECT_EQ(stage4_budget(0.3, 11, 1), 2);  // ⌊μN − N_c⌋
}

// Listing 2's shares weigh by 1/d² like stage 3's: two receivers at distances 1 and 2 take 4/5
// and 1/5 of (1 − λ)·F (uniform weights would give half each).
TEST(Stage4, SharesWeighByInverseSquareDistance) {
  const Adjacency adj = graph(3, {{0, 1}, {0, 2}});
  MatX3 X(3, 3);
  X << 0, 0, 0, 1, 0, 0, 0, 2, 0;
  MatX3 F = MatX3::Zero(3, 3);
  F.row(0) << 0, 0, -10;
  RedistScratch s;
  std::vector<int> border, reached;
  border_points(adj, {0}, s, border);
  stage4({X, adj, {0}, border, 0.5, 10, 1.0}, F, s, reached);
  EXPECT_EQ(reached, (std::vector<int>{1, 2}));
  EXPECT_NEAR(F(1, 2), -4.0, 1e-12);
  EXPECT_NEAR(F(2, 2), -1.0, 1e-12);
  EXPECT_NEAR(F(0, 2), -5.0, 1e-12);
}

// Listing 1 is breadth-first: ring d passes on to ring d + 1 in the order the rings were found.
// On a unit square rooted at 0 with the force at the root, 0 splits (1 − λ)·F equally over 1 and
// 3 (both at distance 1); then 1, first in its ring, passes to 2, and 3 finds no kid. A
// last-in-first-out queue would let 3 pass to 2 instead, and a depth-first walk (0 → 1 → 2 → 3)
// would give 0 a single kid.
TEST(Stage3, BreadthFirstRingsPassInTheirOrder) {
  const Adjacency adj = graph(4, {{0, 1}, {1, 2}, {2, 3}, {3, 0}});
  MatX3 X(4, 3);
  X << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0;
  MatX3 F = MatX3::Zero(4, 3);
  F.row(0) << 0, 0, -1;
  const double l = 0.3;
  RedistScratch s;
  std::vector<int> roots;
  stage3({X, adj, {0, 1, 2, 3}, {0.9, 0.5, 0.1, 0.5}, l, 1.0}, F, s, roots);
  ASSERT_EQ(roots, std::vector<int>{0});
  EXPECT_NEAR(F(0, 2), -l, 1e-15);
  EXPECT_NEAR(F(1, 2), -l * (1 - l) / 2, 1e-15);
  EXPECT_NEAR(F(2, 2), -(1 - l) * (1 - l) / 2, 1e-15);
  EXPECT_NEAR(F(3, 2), -(1 - l) / 2, 1e-15);
  EXPECT_NEAR(total(F).z(), -1.0, 1e-15);
}

// The moment correction: afterwards the set's moment is the target and its sum unchanged, and the
// correction is the smallest such (a rigid-rotation field b × r, orthogonal to every other
// correction that keeps both: adding one of those only makes it longer).
TEST(Moment, RestoreMomentKeepsTheSumAndReachesTheTargetWithTheLeastChange) {
  const int n = 13;  // point 12 is outside the set
  MatX3 X(n, 3), F = MatX3::Zero(n, 3);
  for (int i = 0; i < n; ++i) {
    X.row(i) << std::sin(1.3 * i), std::cos(0.7 * i), 0.1 * i;
    F.row(i) << 0.2 * std::cos(i), 0.1 * i - 0.4, 1.0 + 0.05 * i;
  }
  const std::vector<int> a = {0, 2, 3, 5, 7}, b = {1, 4, 6, 8, 9, 10, 11};
  const Vec3 target(0.3, -0.2, 0.05), sum0 = total(F);
  const MatX3 F0 = F;
  EXPECT_LT(restore_moment(X, a, b, target, F), 1e-12);
  Vec3 m = Vec3::Zero();
  for (int i = 0; i < 12; ++i) m += row3(X, i).cross(row3(F, i));  // the set's moment
  EXPECT_LT((m - target).norm(), 1e-12);
  EXPECT_LT((total(F) - sum0).norm(), 1e-12);
  // The least change: ΔF is a rotation field b × (x − c) with zero sum, orthogonal to every field
  // with zero sum and moment (b·Σ r × h = 0), so adding one only lengthens it. A rotation field
  // satisfies (ΔF_i − ΔF_j)·(x_i − x_j) = 0 for every pair.
  const MatX3 d = F - F0;
  for (int i : a)
    for (int j : b) EXPECT_NEAR((d.row(i) - d.row(j)).dot(X.row(i) - X.row(j)), 0.0, 1e-12) << i << " " << j;
  for (int i = 0; i < n; ++i)  // nothing outside the set moves
    if (std::find(a.begin(), a.end(), i) == a.end() && std::find(b.begin(), b.end(), i) == b.end()) {
      EXPECT_EQ(d.row(i).norm(), 0.0);
    }
  // Collinear points cannot carry a moment about their line: the component along it is left.
  MatX3 L(3, 3), FL = MatX3::Zero(3, 3);
  L << 0, 0, 0, 1, 0, 0, 2, 0, 0;
  const double left = restore_moment(L, {0, 1}, {2}, Vec3(1, 0, 0), FL);
  EXPECT_NEAR(left, 1.0, 1e-12);
  EXPECT_TRUE(FL.allFinite());
  EXPECT_LT(FL.norm(), 1e-12);
}
