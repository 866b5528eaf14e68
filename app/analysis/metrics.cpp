#include "app/analysis/metrics.hpp"

#include <algorithm>
#include <cmath>

namespace analysis {

double relative_l2_resampled(const std::vector<double>& t_ref, const std::vector<Vec3>& F_ref,
                             const std::vector<double>& t, const std::vector<Vec3>& F) {
  const size_t n = std::min(t.size(), F.size());
  double num = 0, den = 0;
  for (size_t k = 0; k < t_ref.size() && k < F_ref.size(); ++k) {
    Vec3 f = Vec3::Zero();
    if (n > 0) {
      const auto it = std::lower_bound(t.begin(), t.begin() + static_cast<std::ptrdiff_t>(n), t_ref[k]);
      const size_t j = static_cast<size_t>(it - t.begin());
      if (j == 0) f = F[0];
      else if (j >= n) f = F[n - 1];
      else {
        const double span = t[j] - t[j - 1];
        const double a = span > 0 ? (t_ref[k] - t[j - 1]) / span : 1.0;
        f = (1 - a) * F[j - 1] + a * F[j];
      }
    }
    num += (f - F_ref[k]).squaredNorm();
    den += F_ref[k].squaredNorm();
  }
  return den > 0 ? std::sqrt(num / den) : 0.0;
}

std::vector<bool> pareto_front(const std::vector<double>& cost, const std::vector<double>& err) {
  const size_t n = std::min(cost.size(), err.size());
  std::vector<bool> on(n, false);
  for (size_t i = 0; i < n; ++i) {
    if (!std::isfinite(err[i]) || !std::isfinite(cost[i])) continue;
    bool dominated = false;
    for (size_t j = 0; j < n && !dominated; ++j)
      dominated = j != i && std::isfinite(err[j]) && cost[j] <= cost[i] && err[j] <= err[i] &&
                  (cost[j] < cost[i] || err[j] < err[i]);
    on[i] = !dominated;
  }
  return on;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  const size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(m), v.end());
  return v[m];
}

Continuity force_continuity(const std::vector<Vec3>& f) {
  Continuity c;
  const size_t n = f.size();
  c.samples = static_cast<int>(n);
  double sum_sq = 0, sum_f = 0;
  for (size_t i = 0; i < n; ++i) {
    const double m = f[i].norm();
    sum_f += m;
    c.max_force = std::max(c.max_force, m);
    if (i == 0) continue;
    const double j = (f[i] - f[i - 1]).norm();
    c.max_jump = std::max(c.max_jump, j);
    sum_sq += j * j;
  }
  if (n > 1) c.rms_jump = std::sqrt(sum_sq / double(n - 1));
  if (n > 0) c.mean_force = sum_f / double(n);
  return c;
}

StepTimeStats step_time_stats(std::vector<double> ms, double deadline_ms) {
  StepTimeStats st;
  st.deadline_ms = deadline_ms;
  st.steps = static_cast<long long>(ms.size());
  if (ms.empty()) return st;
  double sum = 0;
  for (double v : ms) {
    sum += v;
    st.over_deadline += v > deadline_ms;
  }
  std::sort(ms.begin(), ms.end());
  const size_t n = ms.size();
  auto rank = [&](double q) {  // the nearest rank: the smallest value with at least q of the steps at or below it
    const size_t r = static_cast<size_t>(std::ceil(q * static_cast<double>(n)));
    return ms[std::min(n, std::max<size_t>(r, 1)) - 1];
  };
  st.p50 = rank(0.5), st.p90 = rank(0.9), st.p99 = rank(0.99), st.p999 = rank(0.999), st.max = ms.back();
  st.mean = sum / static_cast<double>(n);
  st.realtime_factor = sum > 0 ? deadline_ms * static_cast<double>(n) / sum : 0;
  return st;
}

}  // namespace analysis
