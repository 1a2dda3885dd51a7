#pragma once

#include <set>
#include <string>
#include <string_view>
#include <vector>

namespace roomcast::test {

// Reading the tables of the project's Markdown docs, for the tests that
// hold a doc to the code it describes.

// The rows of every table in `doc` (lines that start with "|"), each as its
// cells with the spaces around them trimmed; header and rule rows included.
std::vector<std::vector<std::string>> table_rows(std::string_view doc);

// The `code` spans of a cell: "`a/`, `b/`" gives {"a/", "b/"}.
std::vector<std::string> code_spans(std::string_view cell);

// The folders ("path/") the tables of `doc` name in their first cells.
std::set<std::string> folders_in_tables(std::string_view doc);

}  // namespace roomcast::test
