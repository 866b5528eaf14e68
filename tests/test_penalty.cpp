#include <gtest/gtest.h>

#include "sim/penalty.hpp"

using namespace sim;

TEST(Penalty, MomentumForceHandComputed) {
  ResponseParams p;
  p.depth_steps = 5;
  PenaltyInputs in;
  in.dt = 0.01;
  in.depth = 0.001;
  in.dir = Vec3(0, 0, 1);
  in.v_point = Vec3(0, 0, -0.1);
  in.mass = 2.0;
  // v_target = 0.001 / (5 · 0.01) = 0.02; F = 2 · (0.02 + 0.1) / 0.01 = 24 N along +z.
  Vec3 F = momentum_penalty(in, p);
  EXPECT_NEAR(F.z(), 24.0, 1e-12);
  EXPECT_NEAR(F.head<2>().norm(), 0.0, 1e-15);
  // Sliding: λ_i λ_j = 6, v_t = 0.05 → friction 0.3 N against the sliding.
  in.v_point = Vec3(0.05, 0, -0.1);
  in.friction_i = 2;
  in.friction_j = 3;
  F = momentum_penalty(in, p);
  EXPECT_NEAR(F.x(), -0.3, 1e-12);
  EXPECT_NEAR(F.z(), 24.0, 1e-12);
  // Friction is capped: it cannot reverse the slide within one step (m·|v_t|/Δt = 10 N).
  in.friction_i = 100;
  F = momentum_penalty(in, p);
  EXPECT_NEAR(F.x(), -10.0, 1e-12);
  // Friction off (an effect the scene can drop).
  p.friction = false;
  EXPECT_NEAR(momentum_penalty(in, p).x(), 0.0, 1e-15);
}

TEST(Penalty, TwoPointReducedMassAndNoAdhesion) {
  ResponseParams p;
  p.depth_steps = 1;
  PenaltyInputs in;
  in.dt = 0.1;
  in.depth = 0.01;
  in.dir = Vec3(1, 0, 0);
  in.mass = 1.0;
  in.mass_other = 3.0;  // reduced mass 0.75
  // Both at rest: v_target = 0.1 m/s; F = 0.75 · 0.1 / 0.1 = 0.75 N.
  EXPECT_NEAR(momentum_penalty(in, p).x(), 0.75, 1e-12);
  // Already separating faster than the target: no pull back.
  in.v_point = Vec3(0.5, 0, 0);
  EXPECT_EQ(momentum_penalty(in, p).norm(), 0.0);
}

TEST(Penalty, Baselines) {
  ResponseParams p;
  p.stiffness = 100;
  p.alpha = 10;
  PenaltyInputs in;
  in.depth = 0.02;
  in.dir = Vec3(0, 1, 0);
  p.method = Method::Linear;
  EXPECT_NEAR(penalty_force(in, p).y(), 2.0, 1e-12);
  p.method = Method::Exponential;
  EXPECT_NEAR(penalty_force(in, p).y(), 100.0 / 10 * (std::exp(0.2) - 1), 1e-12);
  in.depth = 1e-9;  // same slope as linear at d = 0
  EXPECT_NEAR(penalty_force(in, p).y() / 1e-9, 100.0, 1e-3);
  in.depth = 1e6;  // clamped: finite
  EXPECT_TRUE(penalty_force(in, p).allFinite());
  EXPECT_THROW(parse_method("bogus"), InputError);
  EXPECT_EQ(parse_method("intersected"), Method::Intersected);
}
