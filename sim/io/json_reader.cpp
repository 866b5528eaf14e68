#include "sim/io/json_reader.hpp"

#include <algorithm>
#include <cstdlib>
#include <vector>

namespace sim {

std::string json_type_name(const json& v) {
  if (v.is_null()) return "null";
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  if (v.is_number()) {
    std::ostringstream os;
    os << v.get<double>();
    return os.str();
  }
  if (v.is_string()) return "\"" + v.get<std::string>() + "\"";
  if (v.is_array()) return "an array";
  return "an object";
}

std::string json_pointer_escape(const std::string& k) {
  std::string r;
  for (char c : k) {
    if (c == '~') r += "~0";
    else if (c == '/') r += "~1";
    else r += c;
  }
  return r;
}

namespace {

// Nesting deeper than any scene needs is refused before parsing (bounded memory and stack).
void check_depth(const std::string& text, const std::string& path, int max_depth) {
  int depth = 0, line = 1;
  size_t col = 0;
  bool in_str = false, esc = false;
  for (char c : text) {
    ++col;
    if (c == '\n') {
      ++line;
      col = 0;
    }
    if (in_str) {
      if (esc) esc = false;
      else if (c == '\\') esc = true;
      else if (c == '"') in_str = false;
      continue;
    }
    if (c == '"') in_str = true;
    else if (c == '[' || c == '{') {
      if (++depth > max_depth)
        throw InputError(path + ":" + std::to_string(line) + ":" + std::to_string(col) + ": expected at most " +
                         std::to_string(max_depth) + " levels of nesting");
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
}

// A key twice in one object is refused (the parser would keep the last silently), naming its
// pointer: the path of open objects and arrays is tracked through the parser's events.
class DuplicateKeys {
 public:
  explicit DuplicateKeys(const std::string& path) : path_(path) {}
  bool operator()(int, json::parse_event_t ev, json& parsed) {
    using E = json::parse_event_t;
    switch (ev) {
      case E::object_start:
      case E::array_start: open_.push_back({ev == E::object_start, {}, 0}); break;
      case E::key: {
        auto& keys = open_.back().keys;
        const std::string k = parsed.get<std::string>();
        if (std::find(keys.begin(), keys.end(), k) != keys.end())
          throw InputError(path_ + ": " + pointer(k) + ": duplicate key (each key once per object)");
        keys.push_back(k);
        break;
      }
      case E::object_end:
      case E::array_end:
        open_.pop_back();
        element_done();
        break;
      case E::value: element_done(); break;
    }
    return true;
  }

 private:
  struct Level {
    bool object;
    std::vector<std::string> keys;  // this object's keys so far
    size_t index = 0;               // this array's next element
  };
  std::string pointer(const std::string& key) const {  // of `key` in the innermost open object
    std::string p;
    for (size_t i = 0; i + 1 < open_.size(); ++i)
      p += "/" + (open_[i].object ? json_pointer_escape(open_[i].keys.back()) : std::to_string(open_[i].index));
    return p + "/" + json_pointer_escape(key);
  }
  void element_done() {
    if (!open_.empty() && !open_.back().object) ++open_.back().index;
  }
  const std::string& path_;
  std::vector<Level> open_;
};

// A syntax error at the parser's byte offset, as line and column.
[[noreturn]] void syntax_error(const json::parse_error& e, const std::string& text, const std::string& path) {
  // Byte offset → line and column.
  const size_t off = std::min<size_t>(e.byte, text.size());
  int line = 1;
  size_t col = 1;
  for (size_t i = 0; i + 1 < off; ++i) {
    if (text[i] == '\n') ++line, col = 1;
    else ++col;
  }
  std::string what = e.what();
  const auto p = what.find("syntax error");
  // An error at the last byte: the text stops inside a value (a file cut short, an unfinished edit).
  const bool at_end = e.byte >= text.size();
  throw InputError(path + ":" + std::to_string(line) + ":" + std::to_string(col) + ": expected valid JSON (" +
                   (p == std::string::npos ? what : what.substr(p)) + ")" +
                   (at_end && !text.empty() ? ": the text ends there, cut short?" : ""));
}

// A number out of double range ("1e999"): name it and where it first occurs.
[[noreturn]] void range_error(const json::exception& e, const std::string& text, const std::string& path) {
  std::string what = e.what(), lit;
  const auto q = what.find('\'');
  if (q != std::string::npos) lit = what.substr(q + 1, what.find('\'', q + 1) - q - 1);
  std::string where;
  if (const size_t off = lit.empty() ? std::string::npos : text.find(lit); off != std::string::npos) {
    const int line =
        1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(off), '\n'));
    const size_t nl = text.rfind('\n', off);
    where = ":" + std::to_string(line) + ":" + std::to_string(off - (nl == std::string::npos ? 0 : nl + 1) + 1);
  }
  throw InputError(path + where + ": expected a number within double range" + (lit.empty() ? "" : ", found " + lit));
}

}  // namespace

json parse_json_text(const std::string& text, const std::string& path, int max_depth) {
  check_depth(text, path, max_depth);
  DuplicateKeys keys(path);
  const json::parser_callback_t track = [&keys](int depth, json::parse_event_t ev, json& parsed) {
    return keys(depth, ev, parsed);
  };
  try {
    return json::parse(text, track);
  } catch (const json::parse_error& e) {
    syntax_error(e, text, path);
  } catch (const json::exception& e) {
    range_error(e, text, path);
  }
}

void apply_override(json& doc, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError("--set " + assignment + ": expected POINTER=VALUE, e.g. /simulation/dt=0.0005");
  std::string key = assignment.substr(0, eq), value = assignment.substr(eq + 1);
  if (key[0] != '/') {
    std::string p = "/";
    for (char c : key) p += (c == '.') ? '/' : c;
    key = p;
  }
  json v;
  try {
    v = json::parse(value);
  } catch (const json::exception&) {
    v = value;  // a bare word is a string
  }
  try {
    json::json_pointer ptr(key);
    // Missing object keys are created (unknown ones are then rejected by validation); array
    // indices must exist, so "/bodies/7/…" on a two-body scene is an error, not a new body.
    const json* cur = &doc;
    std::string walked;
    std::stringstream parts(key.substr(1));
    std::string part;
    while (cur && std::getline(parts, part, '/')) {
      if (cur->is_array()) {
        char* end = nullptr;
        const long idx = std::strtol(part.c_str(), &end, 10);
        if (part.empty() || *end || idx < 0 || static_cast<size_t>(idx) >= cur->size())
          throw InputError("--set " + assignment + ": " + (walked.empty() ? "/" : walked) + " has " +
                           std::to_string(cur->size()) + " elements, expected an index below that");
        cur = &(*cur)[idx];
      } else if (cur->is_object()) {
        auto it = cur->find(part);
        cur = it == cur->end() ? nullptr : &*it;
      } else {
        throw InputError("--set " + assignment + ": " + walked + " is not an object or array");
      }
      walked += "/" + part;
    }
    if (v.is_null()) {
      // POINTER=null removes the key (no scene key takes null): the schema then applies its
      // default, or says the key is required. An array element cannot be removed this way.
      if (ptr.empty() || !doc.contains(ptr)) return;
      json& parent = doc[ptr.parent_pointer()];
      if (!parent.is_object())
        throw InputError("--set " + assignment + ": only an object's key can be removed, not an array element");
      parent.erase(ptr.back());
      return;
    }
    doc[ptr] = v;
  } catch (const json::parse_error&) {
    throw InputError("--set " + assignment +
                     ": expected a JSON pointer such as /bodies/0/material/young_modulus ('/' before each key; in a "
                     "key, '~' written ~0 and '/' written ~1)");
  } catch (const json::exception& e) {
    std::string what = e.what();  // without nlohmann's "[json.exception.type_error.305] "
    if (const size_t b = what.find("] "); what.rfind("[json.exception", 0) == 0 && b != std::string::npos)
      what = what.substr(b + 2);
    throw InputError("--set " + assignment + ": cannot set this pointer in the scene (" + what + ")");
  }
}

}  // namespace sim
