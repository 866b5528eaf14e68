// What one study configuration records, and its result file: the job's output in a planned study
// (`study --plan DIR --job K` writes DIR/results/job-K.cbor), read back by `--collect`.
// Arrays are stored as raw little-endian doubles inside CBOR, so every number reads back bit for
// bit; each file names the plan it belongs to.
#pragma once
#include <nlohmann/json.hpp>
#include <cstdint>
#include <string>
#include <vector>

#include "sim/world.hpp"

namespace app {

struct RunData {
  std::vector<double> t;                   // per step, s
  std::vector<sim::Vec3> F;                // per step: the probe's feedback force or the net contact force on body 0, N
  std::vector<std::vector<sim::MatX3>> x;  // per sample, per body: displacement x − X, m (empty: not recorded)
  std::vector<std::vector<uint8_t>> ever;  // per body, per vertex: 1 if it ever collided
  std::vector<sim::MatX3> V;               // per body, the rest mesh's vertices (#V×3)
  std::vector<sim::MatX4i> T;              // per body, its tets (#T×4)
  double max_depth = 0, cg_mean = 0;
  sim::StageTimes med;              // medians per stage, ms
  double ms_step = 0, ms_mean = 0;  // median and mean wall time of a step, ms
  // Each step's whole wall time against its deadline Δt: p99, p99.9, max (ms), steps over Δt.
  double ms_p99 = 0, ms_p999 = 0, ms_max = 0;
  long long over_deadline = 0;
  std::string failed;               // non-empty: the configuration diverged (its message)
  int tets = 0, vertices = 0, steps = 0;
  double dt = 0;
  long long tunnelling = 0;
  std::string machine, date;  // where and when it ran
  // Real time on the machine it ran on: no step over Δt at p99.9, none over 2Δt.
  bool keeps_realtime() const {
    return failed.empty() && steps > 0 && ms_p999 <= dt * 1e3 && ms_max <= 2 * dt * 1e3;
  }
};

// Which job of which plan a result is: the plan's id, the job's line in jobs.txt (1-based) and
// its configuration (StudyJob::what).
struct ResultStamp {
  std::string plan;
  int job = 0;
  std::string configuration;
};
// The result file's bytes, stamped, with a checksum over all of it.
std::string result_bytes(const RunData& d, const ResultStamp& stamp);
// Reads a result file written for `stamp`. False (with the reason in `why`) when the file is
// missing, unreadable, damaged (its checksum), another plan's or another job's (a file copied
// under another name).
bool read_result(const std::string& path, const ResultStamp& stamp, RunData& d, std::string& why);
// The same from the file's bytes (read_result's reader; a fuzz target's entry). Never throws.
bool parse_result(const std::string& bytes, const ResultStamp& stamp, RunData& d, std::string& why);
// A result file's CBOR as a document, its nesting bounded; throws std::runtime_error.
nlohmann::json result_document(const std::string& bytes);
// The checksum a result's CBOR document carries (over everything but the "checksum" key).
std::string result_checksum(const nlohmann::json& j);

}  // namespace app
