#include "app/csv_table.hpp"

#include "sim/base/types.hpp"

namespace app {

CsvTable parse_csv_table(const std::string& text, const std::string& path) {
  CsvTable t;
  size_t i = 0;
  int line = 1;
  auto fail = [&](int at, const std::string& what) { throw sim::InputError(path + ":" + std::to_string(at) + ": " + what); };
  // One record from i: its fields, i left after its line end. A blank line is no fields.
  auto record = [&](std::vector<std::string>& fields) {
    fields.clear();
    const int start = line;
    if (i < text.size() && (text[i] == '\n' || (text[i] == '\r' && i + 1 < text.size() && text[i + 1] == '\n'))) {
      i += text[i] == '\r' ? 2 : 1;
      ++line;
      return start;
    }
    std::string f;
    for (;;) {
      f.clear();
      if (i < text.size() && text[i] == '"') {
        const int opened = line;
        for (++i;; ++i) {
          if (i >= text.size()) fail(opened, "expected a closing quote for the field opened on this line");
          if (text[i] == '"') {
            if (i + 1 < text.size() && text[i + 1] == '"') f += '"', ++i;
            else break;
          } else {
            if (text[i] == '\n') ++line;
            f += text[i];
          }
        }
        ++i;  // past the closing quote: a separator, a line end or the end must follow
        if (i < text.size() && text[i] != ',' && text[i] != '\n' && !(text[i] == '\r' && i + 1 < text.size() && text[i + 1] == '\n'))
          fail(line, "expected a comma or a line end after a closing quote");
      } else {
        while (i < text.size() && text[i] != ',' && text[i] != '\n' &&
               !(text[i] == '\r' && i + 1 < text.size() && text[i + 1] == '\n'))
          f += text[i++];
      }
      fields.push_back(f);
      if (i >= text.size()) return start;
      if (text[i] == ',') {
        ++i;
        continue;
      }
      i += text[i] == '\r' ? 2 : 1;  // the line end
      ++line;
      return start;
    }
  };
  std::vector<std::string> fields;
  while (i < text.size() && t.head.empty()) {
    record(fields);
    if (!fields.empty()) t.head = fields;
    else break;  // a blank first line: no header
  }
  if (t.head.empty()) fail(1, "expected a header line of columns");
  while (i < text.size()) {
    const int at = record(fields);
    if (fields.empty()) continue;
    if (fields.size() != t.head.size())
      fail(at, "expected " + std::to_string(t.head.size()) + " columns, found " + std::to_string(fields.size()));
    t.rows.push_back(fields);
    t.row_line.push_back(at);
  }
  return t;
}

}  // namespace app
