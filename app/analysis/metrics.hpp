// Metrics over simulated signals: the study's force error and Pareto front, medians, the
// force-continuity statistics of a feedback force, and the distribution of step wall times.
#pragma once
#include <vector>

#include "sim/base/types.hpp"

namespace analysis {

using sim::Vec3;

// Accuracy metrics of the accuracy/time study.
// sqrt(Σ_k |F(t_ref[k]) − F_ref[k]|² / Σ_k |F_ref[k]|²), F linearly interpolated in t (held
// constant outside [t.front(), t.back()]). t_ref and t ascending; 0 when F_ref is all zero.
double relative_l2_resampled(const std::vector<double>& t_ref, const std::vector<Vec3>& F_ref,
                             const std::vector<double>& t, const std::vector<Vec3>& F);
// Row i is on the Pareto front when no row j has cost_j <= cost_i and err_j <= err_i with one
// strict. NaN errors are never on the front.
std::vector<bool> pareto_front(const std::vector<double>& cost, const std::vector<double>& err);

// Median of v (the upper median for even sizes; 0 when empty). Takes a copy: v is reordered.
double median(std::vector<double> v);

// Force-continuity statistics of a feedback force sampled every step: the largest and the RMS
// step-to-step jump |F_k − F_{k−1}| (N), the mean and largest |F| (N). Zeros for fewer than 2 samples.
struct Continuity {
  double max_jump = 0, rms_jump = 0, mean_force = 0, max_force = 0;
  int samples = 0;
};
Continuity force_continuity(const std::vector<Vec3>& f);

// Step wall times against the deadline each step has in real time (its Δt): percentiles by the
// nearest rank (p999 the 99.9th), the max, and how many steps took longer than the deadline. Real
// time at this Δt means over_deadline == 0 (a haptic trainer: every step before the next is due).
struct StepTimeStats {
  double p50 = 0, p90 = 0, p99 = 0, p999 = 0, max = 0, mean = 0;
  long long steps = 0, over_deadline = 0;
  double deadline_ms = 0;
  double realtime_factor = 0;  // simulated time / wall time of the steps (1: as fast as real time)
};
StepTimeStats step_time_stats(std::vector<double> ms, double deadline_ms);

}  // namespace analysis
