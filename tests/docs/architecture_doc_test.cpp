// docs/architecture.md names every folder of the tree that holds code, in
// its tables: a folder added without a row there (or a row left for a
// folder that is gone) fails here, so the map stays true to the tree.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "tests/docs/doc_tables.hpp"
#include "tests/test_support.hpp"

namespace roomcast::test {
namespace {

namespace fs = std::filesystem;

// Folders that hold no code of the project's, or whose code the doc
// covers by the folder above: tests mirror the source tree (one row for
// tests/), fuzz inputs are data, the page's styles and icons sit in web/.
bool skipped(const fs::path& rel) {
  const std::string first = rel.begin()->string();
  if (first.empty() || first[0] == '.') return true;
  if (first.rfind("build", 0) == 0 || first == "node_modules") return true;
  const std::string s = rel.generic_string();
  return (first == "tests" && s != "tests") || s.rfind("fuzz/corpus", 0) == 0 ||
         s.rfind("fuzz/regressions", 0) == 0 || s.find("node_modules") != std::string::npos;
}

bool is_code(const fs::directory_entry& e) {
  if (!e.is_regular_file()) return false;
  static const std::set<std::string> exts{".cpp", ".hpp", ".inc", ".js", ".mjs", ".py", ".sh"};
  const fs::path& p = e.path();
  if (exts.count(p.extension().string())) return true;
  if (p.filename() == "CMakeLists.txt" || p.filename() == "Dockerfile") return true;
  // Scripts without an extension (scripts/run).
  return p.extension().empty() && (fs::status(p).permissions() & fs::perms::owner_exec) != fs::perms::none;
}

// Every folder under `root` with a file of code in it, as "path/".
std::set<std::string> code_folders(const fs::path& root) {
  std::set<std::string> out;
  for (auto it = fs::recursive_directory_iterator(root); it != fs::recursive_directory_iterator(); ++it) {
    const fs::path rel = fs::relative(it->path(), root);
    if (it->is_directory() && skipped(rel)) {
      it.disable_recursion_pending();
      continue;
    }
    if (rel.has_parent_path() && !skipped(rel.parent_path()) && is_code(*it))
      out.insert(rel.parent_path().generic_string() + "/");
  }
  return out;
}

TEST(ArchitectureDoc, NamesEveryFolderThatHoldsCode) {
  const std::set<std::string> named = folders_in_tables(read_file(source_dir() / "docs/architecture.md"));
  for (const std::string& folder : code_folders(source_dir()))
    EXPECT_TRUE(named.count(folder)) << folder << " holds code but docs/architecture.md has no row for it";
}

TEST(ArchitectureDoc, NamesNoFolderThatIsGone) {
  const std::set<std::string> named = folders_in_tables(read_file(source_dir() / "docs/architecture.md"));
  for (const std::string& folder : named)
    EXPECT_TRUE(fs::is_directory(source_dir() / folder))
        << "docs/architecture.md has a row for " << folder << ", which is not in the tree";
}

// The check itself: a table row names its folders in its first cell only.
TEST(ArchitectureDoc, ReadsFoldersFromTheFirstCellOfTableRows) {
  const std::string doc =
      "text `prose/` is not a row\n"
      "| folder | what |\n|---|---|\n"
      "| `common/` | `not/this/` either |\n"
      "| `server/net/`, `server/stream/` | two |\n";
  EXPECT_EQ(folders_in_tables(doc), (std::set<std::string>{"common/", "server/net/", "server/stream/"}));
}

TEST(ArchitectureDoc, FindsAFolderWithCodeThatNoRowNames) {
  const temp_dir dir;
  fs::create_directories(dir.path() / "newpart");
  dir.write("newpart/thing.cpp", "int x;\n");
  dir.write("README.md", "text\n");
  fs::create_directories(dir.path() / "tests/newpart");
  dir.write("tests/newpart/thing_test.cpp", "int y;\n");
  EXPECT_EQ(code_folders(dir.path()), (std::set<std::string>{"newpart/"}));
}

}  // namespace
}  // namespace roomcast::test
