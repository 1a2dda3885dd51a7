#include "level/op_table.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <boost/json.hpp>

#include "tests/test_support.hpp"

namespace roomcast::level {
namespace {

namespace json = boost::json;

std::set<std::string> table_names() {
  std::set<std::string> names;
  for (const op_spec& s : op_table()) names.emplace(s.name);
  return names;
}

// The names written `like_this` in `text`.
std::vector<std::string> code_names(const std::string& text) {
  static const std::regex code("`([a-z_]+)`");
  std::vector<std::string> out;
  for (std::sregex_iterator it(text.begin(), text.end(), code), end; it != end; ++it)
    out.push_back((*it)[1].str());
  return out;
}

// Each "| `op` | fields |" row of docs/protocol.md's table of edit ops:
// the op names of its first cell, and its second cell.
std::vector<std::pair<std::vector<std::string>, std::string>> protocol_doc_rows() {
  std::istringstream doc(test::read_file(test::source_dir() / "docs/protocol.md"));
  std::vector<std::pair<std::vector<std::string>, std::string>> rows;
  std::string line;
  bool editing = false, table = false;
  while (std::getline(doc, line)) {
    if (line.starts_with("## ")) editing = line == "## Editing";
    if (editing && line.starts_with("| op | fields (besides `op`) |")) table = true;
    if (!table) continue;
    if (!line.starts_with("|")) break;
    const auto bar = line.find('|', 1);
    const std::string first = line.substr(1, bar - 1), rest = line.substr(bar + 1);
    if (auto names = code_names(first); !names.empty()) rows.emplace_back(std::move(names), rest);
  }
  return rows;
}

TEST(OpTable, NamesEachOpOnceAndFindsIt) {
  EXPECT_EQ(table_names().size(), op_table().size());
  for (const op_spec& s : op_table()) {
    EXPECT_EQ(find_op(s.name), &s) << s.name;
    // A document edit has a function to apply it; the session's ops do not.
    EXPECT_EQ(s.apply != nullptr, s.handling == op_handling::document) << s.name;
    // Only a document edit may stand in a batch (a batch is one that may not).
    if (s.batchable) {
      EXPECT_EQ(s.handling, op_handling::document) << s.name;
    }
    EXPECT_EQ(s.target.empty(), s.action.empty()) << s.name;
  }
  EXPECT_EQ(find_op("fly"), nullptr);
  EXPECT_EQ(op_of(json::object{{"op", "undo"}})->handling, op_handling::undo);
  EXPECT_EQ(op_of(json::object{{"op", 7}}), nullptr);
}

TEST(OpTable, ApplyEditRefusesTheOpsTheSessionHandles) {
  asset_store assets(std::filesystem::temp_directory_path());
  const edit_context ctx{assets, assets.root()};
  for (const op_spec& s : op_table()) {
    if (s.handling == op_handling::document) continue;
    id_counters ids;
    const edit_result r = apply_edit(level_doc{}, json::object{{"op", s.name}}, ids, ctx);
    ASSERT_TRUE(std::holds_alternative<edit_failure>(r)) << s.name;
    EXPECT_EQ(std::get<edit_failure>(r).message,
              "op: \"" + std::string(s.name) + "\" is not an edit of the document: the session handles it");
  }
}

// docs/protocol.md "Editing" lists every op of the table, and no other; its
// batch row names the ops that may not stand in a batch.
TEST(OpTable, ProtocolDocListsEveryOp) {
  const auto rows = protocol_doc_rows();
  ASSERT_FALSE(rows.empty()) << "docs/protocol.md has no table of edit ops under \"## Editing\"";
  std::set<std::string> documented;
  for (const auto& [names, fields] : rows) documented.insert(names.begin(), names.end());
  for (const std::string& name : table_names())
    EXPECT_TRUE(documented.contains(name)) << "docs/protocol.md \"Editing\" lacks the op " << name;
  for (const std::string& name : documented)
    EXPECT_NE(find_op(name), nullptr) << "docs/protocol.md \"Editing\" lists " << name
                                      << ", which the op table (level/op_table.cpp) does not hold";

  const auto batch =
      std::find_if(rows.begin(), rows.end(), [](const auto& r) { return r.first[0] == "batch"; });
  ASSERT_NE(batch, rows.end());
  const std::string& text = batch->second;
  const auto but = text.find(" but ");
  ASSERT_NE(but, std::string::npos) << text;
  const auto excluded = code_names(text.substr(but));
  std::set<std::string> not_batchable;
  for (const op_spec& s : op_table())
    if (!s.batchable) not_batchable.emplace(s.name);
  EXPECT_EQ(std::set<std::string>(excluded.begin(), excluded.end()), not_batchable) << text;
}

// The fuzz target's dictionary (fuzz/dict/protocol.dict) holds every op
// name, so that the fuzzer reaches every op.
TEST(OpTable, FuzzDictionaryHoldsEveryOp) {
  const std::string dict = test::read_file(test::source_dir() / "fuzz/dict/protocol.dict");
  ASSERT_FALSE(dict.empty());
  for (const op_spec& s : op_table())
    EXPECT_NE(dict.find("\"\\\"" + std::string(s.name) + "\\\"\""), std::string::npos)
        << "fuzz/dict/protocol.dict lacks the op " << s.name;
}

// The page's copy of the table (web/js/editor/ops.js) is the table: the same ops
// in the same order, each with the same batchable, target and action.
TEST(OpTable, PageOpListIsTheTable) {
  const std::string js = test::read_file(test::source_dir() / "web/js/editor/ops.js");
  static const std::regex entry(
      R"(\{ name: '([a-z_]+)', batchable: (true|false), target: (null|'[a-z]+'), action: (null|'[a-z]+') \})");
  const auto unquote = [](const std::string& v) {
    return v == "null" ? std::string() : v.substr(1, v.size() - 2);
  };
  std::vector<std::string> page, table;
  for (std::sregex_iterator it(js.begin(), js.end(), entry), end; it != end; ++it)
    page.push_back((*it)[1].str() + " " + (*it)[2].str() + " " + unquote((*it)[3].str()) + " " +
                   unquote((*it)[4].str()));
  for (const op_spec& s : op_table())
    table.push_back(std::string(s.name) + (s.batchable ? " true " : " false ") + std::string(s.target) + " " +
                    std::string(s.action));
  EXPECT_EQ(page, table) << "web/js/editor/ops.js and level/op_table.cpp disagree";
}

}  // namespace
}  // namespace roomcast::level
