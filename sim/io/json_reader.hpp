// Reading JSON documents for validation: text → json with the nesting bounded and syntax errors
// at "file:line:column"; typed accessors over one object that write what they read (defaults
// filled in) into a normalized copy, name the JSON pointer in every error and refuse unknown
// keys; "--set POINTER=VALUE" overrides. Every error is one line, thrown as InputError.
#pragma once
#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "sim/base/types.hpp"

namespace sim {

using nlohmann::json;

// A value as an error message shows it: null, true, 3.5, "text", an array, an object.
std::string json_type_name(const json& v);
// A key as a JSON pointer token (~ → ~0, / → ~1).
std::string json_pointer_escape(const std::string& key);

// Parses text; nesting deeper than max_depth is refused before parsing (bounded memory and stack).
// path names the document in errors.
json parse_json_text(const std::string& text, const std::string& path, int max_depth = 64);

// Applies one override "POINTER=VALUE" (or "a.b.0.c=VALUE") to a document. VALUE is JSON when it
// parses as JSON, else a string; VALUE null removes an object's key (so a probe path can switch
// from "keys" to "csv"). Throws InputError naming the override.
void apply_override(json& doc, const std::string& assignment);

// A validating view of one JSON object: reads keys with defaults and ranges, writes what it read
// into the normalized output, and rejects keys it never read (finish()).
class JsonObject {
 public:
  JsonObject(const json* j, std::string ptr, json* out, const std::string* file)
      : j_(j), ptr_(std::move(ptr)), out_(out), file_(file) {
    if (!j_->is_object()) fail_at(ptr_, "expected an object, found " + json_type_name(*j_));
    *out_ = json::object();
  }
  [[noreturn]] void fail_at(const std::string& ptr, const std::string& what) const {
    throw InputError(*file_ + ": " + (ptr.empty() ? "/" : ptr) + ": " + what);
  }
  [[noreturn]] void fail(const std::string& key, const std::string& what) const { fail_at(at(key), what); }
  std::string at(const std::string& key) const { return ptr_ + "/" + json_pointer_escape(key); }
  const std::string& ptr() const { return ptr_; }
  // Also marks key as one this object accepts (an optional key read only when present).
  bool has(const std::string& key) const {
    known_.insert(key);
    return j_->contains(key);
  }
  const json* raw(const std::string& key) {
    used_.insert(key);
    auto it = j_->find(key);
    return it == j_->end() ? nullptr : &*it;
  }

  double number(const std::string& key, double def, double lo, double hi, const std::string& unit,
                bool lo_open = false) {
    const json* v = raw(key);
    double x = def;
    if (v) {
      if (!v->is_number()) fail(key, "expected a number" + unit_text(unit) + ", found " + json_type_name(*v));
      x = v->get<double>();
    }
    const bool ok = std::isfinite(x) && (lo_open ? x > lo : x >= lo) && x <= hi;
    if (!ok) {
      std::ostringstream os;
      os << "expected a number in " << (lo_open ? "(" : "[") << lo << ", " << hi << "]" << unit_text(unit) << ", found "
         << (v ? json_type_name(*v) : std::to_string(x));
      fail(key, os.str());
    }
    (*out_)[key] = x;
    return x;
  }
  int integer(const std::string& key, int def, int lo, int hi) {
    const json* v = raw(key);
    long long x = def;
    if (v) {
      if (!v->is_number_integer() && !(v->is_number_float() && std::floor(v->get<double>()) == v->get<double>() &&
                                       std::abs(v->get<double>()) < 1e15))
        fail(key, "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], found " +
                      json_type_name(*v));
      x = v->is_number_integer() ? v->get<long long>() : static_cast<long long>(v->get<double>());
    }
    if (x < lo || x > hi)
      fail(key, "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], found " +
                    std::to_string(x));
    (*out_)[key] = x;
    return static_cast<int>(x);
  }
  bool boolean(const std::string& key, bool def) {
    const json* v = raw(key);
    bool b = def;
    if (v) {
      if (!v->is_boolean()) fail(key, "expected true or false, found " + json_type_name(*v));
      b = v->get<bool>();
    }
    (*out_)[key] = b;
    return b;
  }
  std::string string(const std::string& key, const std::string& def, const std::vector<std::string>& allowed = {}) {
    const json* v = raw(key);
    std::string s = def;
    if (v) {
      if (!v->is_string()) fail(key, "expected a string" + choices(allowed) + ", found " + json_type_name(*v));
      s = v->get<std::string>();
    }
    if (!allowed.empty() && std::find(allowed.begin(), allowed.end(), s) == allowed.end())
      fail(key, "expected" + choices(allowed) + ", found \"" + s + "\"");
    (*out_)[key] = s;
    return s;
  }
  std::string required_string(const std::string& key) {
    if (!has(key)) fail(key, "expected a string (required)");
    return string(key, "");
  }
  Vec3 vec3(const std::string& key, const Vec3& def, const std::string& unit = "") {
    const json* v = raw(key);
    Vec3 r = def;
    if (v) r = to_vec3(*v, at(key), unit);
    (*out_)[key] = json::array({r.x(), r.y(), r.z()});
    return r;
  }
  Vec3 to_vec3(const json& v, const std::string& ptr, const std::string& unit) const {
    if (!v.is_array() || v.size() != 3)
      fail_at(ptr, "expected an array of 3 numbers" + unit_text(unit) + ", found " + json_type_name(v));
    Vec3 r;
    for (int i = 0; i < 3; ++i) {
      if (!v[i].is_number() || !std::isfinite(v[i].get<double>()))
        fail_at(ptr + "/" + std::to_string(i),
                "expected a finite number" + unit_text(unit) + ", found " + json_type_name(v[i]));
      r[i] = v[i].get<double>();
    }
    return r;
  }
  // A nested object (an empty one when absent).
  JsonObject child(const std::string& key) {
    const json* v = raw(key);
    static const json empty = json::object();
    return JsonObject(v ? v : &empty, at(key), &(*out_)[key], file_);
  }
  // An array (empty when absent); elements are handed out by index.
  const json& array(const std::string& key) {
    const json* v = raw(key);
    static const json empty = json::array();
    if (!v) {
      (*out_)[key] = json::array();
      return empty;
    }
    if (!v->is_array()) fail(key, "expected an array, found " + json_type_name(*v));
    (*out_)[key] = json::array();
    return *v;
  }
  JsonObject element(const std::string& key, const json& arr, size_t i) {
    json& slot = (*out_)[key];
    while (slot.size() <= i) slot.push_back(json::object());
    return JsonObject(&arr[i], at(key) + "/" + std::to_string(i), &slot[i], file_);
  }
  void put(const std::string& key, json v) { (*out_)[key] = std::move(v); }
  // Refuses a key nothing read, listing every key the object accepts and the nearest one.
  void finish() const {
    for (auto it = j_->begin(); it != j_->end(); ++it)
      if (!used_.count(it.key()) && !known_.count(it.key())) {
        std::set<std::string> all = used_;
        all.insert(known_.begin(), known_.end());
        std::string list, nearest;
        size_t best = std::string::npos;
        for (const auto& k : all) {
          list += (list.empty() ? "" : ", ") + k;
          const size_t d = edit_distance(it.key(), k);
          if (d < best) best = d, nearest = k;
        }
        const bool close = !nearest.empty() && best <= std::max<size_t>(2, nearest.size() / 3);
        fail_at(at(it.key()), "unknown key" + (close ? " (did you mean \"" + nearest + "\"?)" : std::string()) +
                                  "; expected one of: " + list);
      }
  }
  const std::string& file() const { return *file_; }

 private:
  static std::string unit_text(const std::string& u) { return u.empty() ? "" : " (" + u + ")"; }
  static std::string choices(const std::vector<std::string>& a) {
    if (a.empty()) return "";
    std::string s = " one of";
    for (size_t i = 0; i < a.size(); ++i) s += (i ? ", \"" : " \"") + a[i] + "\"";
    return s;
  }
  const json* j_;
  std::string ptr_;
  json* out_;
  const std::string* file_;
  std::set<std::string> used_;
  mutable std::set<std::string> known_;  // optional keys looked for with has()
  // Levenshtein distance, for the nearest key.
  static size_t edit_distance(const std::string& a, const std::string& b) {
    std::vector<size_t> row(b.size() + 1);
    for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
    for (size_t i = 1; i <= a.size(); ++i) {
      size_t diag = row[0];
      row[0] = i;
      for (size_t j = 1; j <= b.size(); ++j) {
        const size_t up = row[j];
        row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] != b[j - 1])});
        diag = up;
      }
    }
    return row[b.size()];
  }
};

}  // namespace sim
