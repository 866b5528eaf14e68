#include <gtest/gtest.h>

#include "sim/contact/penalty.hpp"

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
  // Without the cap, the term as printed: λ_iλ_j·|v_t| = 300 · 0.05 = 15 N, past the 10 N that stops the slide.
  p.friction_cap = false;
  EXPECT_NEAR(momentum_penalty(in, p).x(), -15.0, 1e-12);
  p.friction_cap = true;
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

// With the effective mass M = m + θΔt²k the push that sets the separation speed meets M, but
// the approach momentum to cancel is the bare m·v_n: F = (M·v_target − m·v_n)/Δt. Galilean
// invariant (a common velocity changes nothing), and the same as before for m = M.
TEST(Penalty, ApproachMomentumUsesTheBareMass) {
  ResponseParams p;
  p.depth_steps = 2;
  p.friction = false;
  PenaltyInputs in;
  in.dt = 0.01;
  in.depth = 0.002;  // v_target = 0.002 / (2 · 0.01) = 0.1 m/s
  in.dir = Vec3(0, 0, 1);
  in.v_point = Vec3(0, 0, -0.3);
  in.mass = 5.0;
  in.momentum_mass = 1.0;
  // Against the kinematic probe: F = (5 · 0.1 + 1 · 0.3) / 0.01 = 80 N.
  EXPECT_NEAR(momentum_penalty(in, p).z(), 80.0, 1e-12);
  in.momentum_mass = 0;  // not given: the approach at M, as with the bare mass alone
  EXPECT_NEAR(momentum_penalty(in, p).z(), 200.0, 1e-12);
  // Against a body: reduced masses M = 5·5/10 = 2.5 and m = 1·3/4 = 0.75; F = (2.5·0.1 + 0.75·0.3)/0.01.
  in.momentum_mass = 1.0;
  in.mass_other = 5.0;
  in.momentum_mass_other = 3.0;
  const double F = momentum_penalty(in, p).z();
  EXPECT_NEAR(F, 47.5, 1e-12);
  in.v_point += Vec3(0.2, -0.1, 0.7);
  in.v_contact += Vec3(0.2, -0.1, 0.7);
  EXPECT_NEAR(momentum_penalty(in, p).z(), F, 1e-12);
  // Separating faster than the target: still no pull, whatever the masses.
  in.v_point.z() = in.v_contact.z() + 1.0;
  EXPECT_EQ(momentum_penalty(in, p).norm(), 0.0);
  // The friction cap too: sliding at 0.2 m/s with λ_iλ_j = 100 binds at m·|v_t|/Δt with the
  // bare reduced mass 0.75 kg: 15 N (at the effective 2.5 kg it would be 50 N).
  p.friction = true;
  in.friction_i = in.friction_j = 10;
  in.v_point = in.v_contact + Vec3(0.2, 0, 0);
  EXPECT_NEAR(momentum_penalty(in, p).x(), -15.0, 1e-12);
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

// cancel_elastic: the push also cancels the standing normal force, ramped in over cancel_ramp.
TEST(Penalty, CancelElasticAddsTheStandingForceRampedInByDepth) {
  ResponseParams p;
  PenaltyInputs in;
  in.dt = 1e-3;
  in.depth = 2e-4;
  in.mass = in.momentum_mass = 1e-3;
  in.f_normal = -0.5;  // the elastic force pushes the point 0.5 N into the contact
  in.cancel_ramp = 1e-4;
  const double printed = momentum_penalty(in, p).z();
  EXPECT_NEAR(printed, 1e-3 * (2e-4 / (2 * 1e-3)) / 1e-3, 1e-12);  // eq. 1: off by default, f_normal unread
  p.cancel_elastic = true;
  EXPECT_NEAR(momentum_penalty(in, p).z(), printed + 0.5, 1e-12);  // past the ramp: in full
  in.depth = 0.5e-4;                                               // half way up the ramp: half of it
  const double plain = 1e-3 * (0.5e-4 / (2 * 1e-3)) / 1e-3;
  EXPECT_NEAR(momentum_penalty(in, p).z(), plain + 0.25, 1e-12);
  in.depth = 0;  // a point joining at depth 0 brings no force
  EXPECT_EQ(momentum_penalty(in, p).z(), 0.0);
  in.depth = 2e-4;
  in.f_normal = 10.0;  // a standing force pulling the point out: no adhesion, the push is 0
  EXPECT_EQ(momentum_penalty(in, p).z(), 0.0);
}
