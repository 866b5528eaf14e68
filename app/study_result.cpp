#include "study_result.hpp"

#include <sys/stat.h>

#include <cstring>
#include <nlohmann/json.hpp>

#include "sim/io/read_file.hpp"
#include "sim/io/scene.hpp"

namespace app {
using nlohmann::json;

namespace {
constexpr const char* kFormat = "softcontact-study-result";
constexpr int kVersion = 2;

// FNV-1a of the result's CBOR without its "checksum" key (nlohmann's objects are ordered maps, so
// the bytes are the same on reading), hex.
std::string checksum_of(json j) {
  j.erase("checksum");
  const std::vector<uint8_t> b = json::to_cbor(j);
  return sim::hash_hex(sim::fnv1a(b.data(), b.size()));
}

template <class T>
json blob(const T* p, size_t n) {
  std::vector<uint8_t> b(n * sizeof(T));
  if (n) std::memcpy(b.data(), p, b.size());
  return json::binary(std::move(b));
}

// A blob of exactly n values of T, or throws.
template <class T>
void unblob(const json& j, T* p, size_t n) {
  const auto& b = j.get_binary();
  if (b.size() != n * sizeof(T)) throw std::runtime_error("an array of the wrong size");
  if (n) std::memcpy(p, b.data(), b.size());
}

// How many values of `per`·T a blob holds: checked before anything is sized by a count the file
// states, so a damaged count cannot ask for more memory than the file's own bytes.
template <class T>
size_t blob_count(const json& j, size_t per) {
  if (!j.is_binary()) throw std::runtime_error("expected binary data");
  const size_t bytes = j.get_binary().size();
  if (bytes % (per * sizeof(T)) != 0) throw std::runtime_error("an array of the wrong size");
  return bytes / (per * sizeof(T));
}

json times(const sim::StageTimes& s) {
  return {s.detect,    s.depth,        s.penalty,        s.stage3,     s.stage4,
          s.integrate, s.model.rotate, s.model.assemble, s.model.solve};
}
sim::StageTimes times_of(const json& j) {
  sim::StageTimes s;
  double* f[] = {&s.detect,    &s.depth,        &s.penalty,        &s.stage3,     &s.stage4,
                 &s.integrate, &s.model.rotate, &s.model.assemble, &s.model.solve};
  if (!j.is_array() || j.size() != 9) throw std::runtime_error("stage times of the wrong shape");
  for (size_t i = 0; i < 9; ++i) *f[i] = j[i].get<double>();
  return s;
}
}  // namespace

std::string result_bytes(const RunData& d, const ResultStamp& stamp) {
  json j;
  j["format"] = kFormat;
  j["version"] = kVersion;
  j["plan"] = stamp.plan;
  j["job"] = stamp.job;
  j["configuration"] = stamp.configuration;
  j["machine"] = d.machine;
  j["date"] = d.date;
  j["t"] = blob(d.t.data(), d.t.size());
  j["F"] = blob(d.F.empty() ? nullptr : d.F[0].data(), 3 * d.F.size());
  json bodies = json::array();
  for (size_t b = 0; b < d.V.size(); ++b) {
    json jb;
    jb["vertices"] = d.V[b].rows();
    jb["tets"] = d.T[b].rows();
    jb["V"] = blob(d.V[b].data(), d.V[b].size());
    jb["T"] = blob(d.T[b].data(), d.T[b].size());
    jb["ever"] = blob(d.ever[b].data(), d.ever[b].size());
    json xs = json::array();
    for (const auto& s : d.x) xs.push_back(blob(s[b].data(), s[b].size()));
    jb["x"] = std::move(xs);
    bodies.push_back(std::move(jb));
  }
  j["bodies"] = std::move(bodies);
  j["samples"] = d.x.size();
  j["max_depth"] = d.max_depth;
  j["cg_mean"] = d.cg_mean;
  j["stage_medians_ms"] = times(d.med);
  j["ms_step"] = d.ms_step;
  j["ms_mean"] = d.ms_mean;
  j["ms_p99"] = d.ms_p99, j["ms_p999"] = d.ms_p999, j["ms_max"] = d.ms_max, j["over_deadline"] = d.over_deadline;
  j["failed"] = d.failed;
  j["tets"] = d.tets;
  j["vertices"] = d.vertices;
  j["steps"] = d.steps;
  j["dt"] = d.dt;
  j["tunnelling"] = d.tunnelling;
  j["checksum"] = checksum_of(j);
  const std::vector<uint8_t> bytes = json::to_cbor(j);
  return std::string(bytes.begin(), bytes.end());
}

bool read_result(const std::string& path, const ResultStamp& stamp, RunData& d, std::string& why) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    why = "no result";
    return false;
  }
  std::string bytes;
  try {
    bytes = sim::read_binary_file(path);
  } catch (const std::exception& e) {
    why = std::string("unreadable (") + e.what() + ")";
    return false;
  }
  return parse_result(bytes, stamp, d, why);
}

std::string result_checksum(const json& j) { return checksum_of(j); }

namespace {
// nlohmann's CBOR reader recurses into arrays, maps and the chunks of indefinite-length strings,
// so a damaged file nested thousands deep overflows the stack. The bytes are walked first,
// without recursion: at most kMaxDepth open arrays or maps, and none of what the tool never writes
// (indefinite lengths, tags). A result is 4 levels deep.
void check_cbor_shape(const std::string& b) {
  constexpr size_t kMaxDepth = 16;
  std::vector<uint64_t> open;  // items still to come in each open array or map
  size_t i = 0;
  auto arg = [&](int ai) -> uint64_t {  // the argument that follows an initial byte
    if (ai < 24) return static_cast<uint64_t>(ai);
    if (ai > 27) throw std::runtime_error("an indefinite length or a reserved byte (not written by softcontact)");
    const size_t n = size_t(1) << (ai - 24);
    if (b.size() - i < n) throw std::runtime_error("cut short");
    uint64_t v = 0;
    for (size_t k = 0; k < n; ++k) v = v << 8 | static_cast<unsigned char>(b[i++]);
    return v;
  };
  do {
    if (i >= b.size()) throw std::runtime_error("cut short");
    const unsigned char c = static_cast<unsigned char>(b[i++]);
    const int major = c >> 5, ai = c & 31;
    uint64_t items = 0;  // the array's or map's items, which the loop below counts down
    if (major == 6) throw std::runtime_error("a tag (not written by softcontact)");
    const uint64_t v = major == 7 && ai < 24 ? 0 : arg(ai);
    if (major == 2 || major == 3) {
      if (v > b.size() - i) throw std::runtime_error("a string longer than the file");
      i += static_cast<size_t>(v);
    } else if (major == 4 || major == 5) {
      if (v > b.size()) throw std::runtime_error("more items than the file has bytes");
      items = major == 5 ? 2 * v : v;
    }
    if (items > 0) {
      if (open.size() == kMaxDepth) throw std::runtime_error("nested deeper than a result is");
      open.push_back(items);
      continue;
    }
    while (!open.empty() && --open.back() == 0) open.pop_back();  // this item completes its parents
  } while (!open.empty());
  if (i != b.size()) throw std::runtime_error("bytes after the document");
}
}  // namespace

json result_document(const std::string& bytes) {
  check_cbor_shape(bytes);
  return json::from_cbor(bytes);
}

bool parse_result(const std::string& bytes, const ResultStamp& stamp, RunData& d, std::string& why) {
  try {
    const json j = result_document(bytes);
    if (!j.is_object() || j.value("format", "") != kFormat || j.value("version", 0) != kVersion)
      throw std::runtime_error("not a study result");
    if (!j.contains("checksum") || !j["checksum"].is_string() || j["checksum"] != checksum_of(j)) {
      why = "damaged (its checksum does not match its contents)";
      return false;
    }
    if (j.at("plan").get<std::string>() != stamp.plan) {
      why = "a result of another plan";
      return false;
    }
    if (j.at("job").get<int>() != stamp.job || j.at("configuration").get<std::string>() != stamp.configuration) {
      why = "the result of job " + std::to_string(j.at("job").get<int>()) + " (" +
            j.at("configuration").get<std::string>() + "), not of this one (a file copied under another name?)";
      return false;
    }
    RunData r;
    r.machine = j.at("machine").get<std::string>();
    r.date = j.at("date").get<std::string>();
    r.t.resize(blob_count<double>(j.at("t"), 1));
    unblob(j.at("t"), r.t.data(), r.t.size());
    r.F.resize(r.t.size());
    unblob(j.at("F"), r.F.empty() ? nullptr : r.F[0].data(), 3 * r.F.size());
    const size_t samples = j.at("samples").get<size_t>();
    if (samples > bytes.size()) throw std::runtime_error("more samples than the file has bytes");
    const json& bodies = j.at("bodies");
    if (!bodies.is_array()) throw std::runtime_error("bodies: expected a list");
    for (const json& jb : bodies)
      if (jb.at("x").size() != samples) throw std::runtime_error("a sample count that disagrees");
    r.x.assign(samples, {});
    for (const json& jb : bodies) {
      const auto nv = jb.at("vertices").get<Eigen::Index>(), nt = jb.at("tets").get<Eigen::Index>();
      if (nv < 0 || nt < 0) throw std::runtime_error("a negative size");
      if (blob_count<double>(jb.at("V"), 3) != static_cast<size_t>(nv) ||
          blob_count<int32_t>(jb.at("T"), 4) != static_cast<size_t>(nt))
        throw std::runtime_error("a body whose counts disagree with its arrays");
      for (const json& xs : jb.at("x"))
        if (blob_count<double>(xs, 3) != static_cast<size_t>(nv)) throw std::runtime_error("a sample of the wrong size");
      sim::MatX3 V(nv, 3);
      sim::MatX4i T(nt, 4);
      unblob(jb.at("V"), V.data(), V.size());
      unblob(jb.at("T"), T.data(), T.size());
      for (Eigen::Index k = 0; k < T.size(); ++k)
        if (T.data()[k] < 0 || T.data()[k] >= nv) throw std::runtime_error("a tet index out of range");
      std::vector<uint8_t> ever(nv);
      unblob(jb.at("ever"), ever.data(), ever.size());
      const json& xs = jb.at("x");
      if (xs.size() != samples) throw std::runtime_error("a sample count that disagrees");
      for (size_t s = 0; s < samples; ++s) {
        r.x[s].emplace_back(nv, 3);
        unblob(xs[s], r.x[s].back().data(), r.x[s].back().size());
      }
      r.V.push_back(std::move(V));
      r.T.push_back(std::move(T));
      r.ever.push_back(std::move(ever));
    }
    r.max_depth = j.at("max_depth").get<double>();
    r.cg_mean = j.at("cg_mean").get<double>();
    r.med = times_of(j.at("stage_medians_ms"));
    r.ms_step = j.at("ms_step").get<double>();
    r.ms_mean = j.at("ms_mean").get<double>();
    r.ms_p99 = j.at("ms_p99").get<double>(), r.ms_p999 = j.at("ms_p999").get<double>();
    r.ms_max = j.at("ms_max").get<double>(), r.over_deadline = j.at("over_deadline").get<long long>();
    r.failed = j.at("failed").get<std::string>();
    r.tets = j.at("tets").get<int>();
    r.vertices = j.at("vertices").get<int>();
    r.steps = j.at("steps").get<int>();
    r.dt = j.at("dt").get<double>();
    r.tunnelling = j.at("tunnelling").get<long long>();
    d = std::move(r);
    return true;
  } catch (const std::exception& e) {
    why = std::string("damaged (") + e.what() + ")";
    return false;
  }
}

}  // namespace app
