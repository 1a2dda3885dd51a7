#include "tests/docs/doc_tables.hpp"

#include <sstream>

namespace roomcast::test {
namespace {

std::string trimmed(std::string_view s) {
  const auto first = s.find_first_not_of(' ');
  if (first == std::string_view::npos) return {};
  return std::string(s.substr(first, s.find_last_not_of(' ') - first + 1));
}

}  // namespace

std::vector<std::vector<std::string>> table_rows(std::string_view doc) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in{std::string(doc)};
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] != '|') continue;
    std::vector<std::string> cells;
    // Cells split at "|" outside code spans (a span may hold a "|").
    std::string cell;
    bool in_code = false;
    for (std::size_t i = 1; i < line.size(); ++i) {
      const char c = line[i];
      if (c == '`') in_code = !in_code;
      if (c == '|' && !in_code) {
        cells.push_back(trimmed(cell));
        cell.clear();
      } else {
        cell += c;
      }
    }
    if (!trimmed(cell).empty()) cells.push_back(trimmed(cell));
    rows.push_back(std::move(cells));
  }
  return rows;
}

std::vector<std::string> code_spans(std::string_view cell) {
  std::vector<std::string> out;
  for (std::size_t open = cell.find('`'); open != std::string_view::npos; open = cell.find('`', open)) {
    const std::size_t close = cell.find('`', open + 1);
    if (close == std::string_view::npos) break;
    out.emplace_back(cell.substr(open + 1, close - open - 1));
    open = close + 1;
  }
  return out;
}

std::set<std::string> folders_in_tables(std::string_view doc) {
  std::set<std::string> out;
  for (const auto& row : table_rows(doc))
    if (!row.empty())
      for (std::string& span : code_spans(row[0]))
        if (!span.empty() && span.back() == '/') out.insert(std::move(span));
  return out;
}

}  // namespace roomcast::test
