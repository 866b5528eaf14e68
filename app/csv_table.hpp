// A CSV table as the tool's own files write it and spreadsheets save it (RFC 4180): a header line,
// then rows of as many fields; fields may be quoted ("a,b", "say ""hi"""), lines end in LF or CRLF.
// What `diff` reads forces.csv and the study's tables with.
#pragma once
#include <string>
#include <vector>

namespace app {

struct CsvTable {
  std::vector<std::string> head;
  std::vector<std::vector<std::string>> rows;
  std::vector<int> row_line;  // the file line each row starts on (1-based; the header is line 1)
};

// Parses text; throws sim::InputError "path:line: expected …" on a missing header, an unclosed
// quote, text after a closing quote or a row whose field count is not the header's. Blank lines
// are skipped.
CsvTable parse_csv_table(const std::string& text, const std::string& path);

}  // namespace app
