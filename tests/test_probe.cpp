#include <gtest/gtest.h>

#include "sim/io/path_csv.hpp"
#include "sim/contact/probe.hpp"
#include "test_util.hpp"

using namespace sim;

TEST(ProbePath, LinearHandComputed) {
  ProbePath p({{0, Vec3(0, 0, 0)}, {1, Vec3(1, 0, 0)}, {3, Vec3(1, 2, 0)}}, Interp::Linear, false);
  EXPECT_TRUE(p.position(0.5).isApprox(Vec3(0.5, 0, 0)));
  EXPECT_TRUE(p.position(2).isApprox(Vec3(1, 1, 0)));
  EXPECT_TRUE(p.velocity(2).isApprox(Vec3(0, 1, 0)));
  EXPECT_TRUE(p.position(-1).isApprox(Vec3(0, 0, 0)));
  EXPECT_TRUE(p.position(5).isApprox(Vec3(1, 2, 0)));
  EXPECT_EQ(p.velocity(5).norm(), 0.0);
}

TEST(ProbePath, CatmullRomHandComputedAndVelocityIsTheDerivative) {
  // Keys on a line at uniform spacing: Catmull–Rom reproduces the line exactly.
  ProbePath line({{0, Vec3(0, 0, 0)}, {1, Vec3(1, 0, 0)}, {2, Vec3(2, 0, 0)}, {3, Vec3(3, 0, 0)}}, Interp::CatmullRom,
                 false);
  EXPECT_TRUE(line.position(1.25).isApprox(Vec3(1.25, 0, 0), 1e-12));
  EXPECT_TRUE(line.velocity(1.25).isApprox(Vec3(1, 0, 0), 1e-12));
  // Middle segment of (0,0),(1,1),(2,0),(3,1) at u = 0.5: 0.5·(2p1 + (p2−p0)/2 ... ) = (1.5, 0.5).
  ProbePath zig({{0, Vec3(0, 0, 0)}, {1, Vec3(1, 1, 0)}, {2, Vec3(2, 0, 0)}, {3, Vec3(3, 1, 0)}}, Interp::CatmullRom,
                false);
  EXPECT_TRUE(zig.position(1.5).isApprox(Vec3(1.5, 0.5, 0), 1e-12));
  const double h = 1e-6;
  for (double t : {0.3, 1.5, 2.7}) {
    Vec3 fd = (zig.position(t + h) - zig.position(t - h)) / (2 * h);
    EXPECT_TRUE(zig.velocity(t).isApprox(fd, 1e-6)) << t;
  }
}

TEST(ProbePath, LoopsAndReadsCsv) {
  ProbePath loop({{0, Vec3(0, 0, 0)}, {1, Vec3(1, 0, 0)}, {2, Vec3(0, 0, 0)}}, Interp::Linear, true);
  EXPECT_TRUE(loop.position(2.5).isApprox(Vec3(0.5, 0, 0)));
  EXPECT_TRUE(loop.position(-0.5).isApprox(Vec3(0.5, 0, 0)));
  EXPECT_TRUE(loop.velocity(3.5).isApprox(Vec3(-1, 0, 0)));
  auto d = testutil::temp_dir("probe");
  auto keys = read_path_csv(testutil::write(d / "p.csv", "t,x,y,z\n0,0,0,0\n0.5, 0.01,0,0\n1,0.02,0.01,0\n"));
  ASSERT_EQ(keys.size(), 3u);
  EXPECT_DOUBLE_EQ(keys[1].p.x(), 0.01);
  try {
    read_path_csv(testutil::write(d / "bad.csv", "t,x,y,z\n0,0,0,0\n1,0,zz,0\n"));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.csv:3: expected four finite numbers"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ProbePath({{0, Vec3::Zero()}, {0, Vec3::Zero()}}, Interp::Linear, false), InputError);
}
