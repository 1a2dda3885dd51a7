// The common ways a doc falls behind the code, caught cheaply: an option
// `roomcast --help` lists that no doc mentions, a repository path a doc
// names that is not in the tree, and a key the page binds that docs/page.md
// does not name.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "tests/docs/doc_tables.hpp"
#include "tests/test_support.hpp"

namespace roomcast::test {
namespace {

namespace fs = std::filesystem;

// The project's prose: README.md, docs/*.md and the folders' own READMEs.
std::vector<fs::path> doc_files() {
  std::vector<fs::path> out{source_dir() / "README.md"};
  for (const auto& e : fs::directory_iterator(source_dir() / "docs"))
    if (e.path().extension() == ".md") out.push_back(e.path());
  for (const char* folder : {"docker", "bench", "tests/browser", "tools", "fuzz"})
    if (fs::exists(source_dir() / folder / "README.md")) out.push_back(source_dir() / folder / "README.md");
  return out;
}

std::string all_docs() {
  std::string text;
  for (const auto& f : doc_files()) text += read_file(f) + "\n";
  return text;
}

std::string run(const std::string& command) {
  std::string out;
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(command.c_str(), "r"), pclose);
  if (!pipe) return out;
  std::array<char, 4096> buf{};
  while (std::size_t n = std::fread(buf.data(), 1, buf.size(), pipe.get())) out.append(buf.data(), n);
  return out;
}

// Whether `word` occurs in `text` not as part of a longer option or name.
bool mentions(const std::string& text, const std::string& word) {
  const auto is_name = [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_';
  };
  for (auto at = text.find(word); at != std::string::npos; at = text.find(word, at + 1)) {
    const std::size_t end = at + word.size();
    if ((at == 0 || !is_name(text[at - 1])) && (end == text.size() || !is_name(text[end]))) return true;
  }
  return false;
}

TEST(DocDrift, EveryOptionOfRoomcastHelpIsDocumented) {
  const std::string help = run(std::string(ROOMCAST_SERVER_BIN) + " --help 2>&1");
  ASSERT_NE(help.find("--port"), std::string::npos) << help;
  const std::string docs = all_docs();
  std::set<std::string> options;
  const std::regex option(R"(--[a-z][a-z0-9-]*)");
  for (std::sregex_iterator it(help.begin(), help.end(), option), end; it != end; ++it)
    options.insert(it->str());
  for (const auto& o : options) EXPECT_TRUE(mentions(docs, o)) << o << " is in --help and in no doc";
}

// A `code` span that names a path in the repository: it starts with one of
// the tree's top folders and holds no placeholder, pattern or ellipsis.
bool names_repo_path(const std::string& span) {
  static const std::regex path(
      R"((bench|codecs|collision|common|docker|docs|fuzz|level|levels|renderer|scripts|server|tests|tools|web)/[A-Za-z0-9_./-]*)");
  if (!std::regex_match(span, path)) return false;
  return span.find("...") == std::string::npos && span.find("..") == std::string::npos;
}

// `text` without its fenced code blocks, whose backticks are not spans.
std::string prose(const std::string& text) {
  std::string out;
  bool fenced = false;
  std::size_t start = 0;
  while (start < text.size()) {
    const std::size_t end = std::min(text.find('\n', start), text.size());
    const std::string line = text.substr(start, end - start);
    if (line.find("```") != std::string::npos)
      fenced = !fenced;
    else if (!fenced)
      out += line + "\n";
    start = end + 1;
  }
  return out;
}

// Whether `span` is a file or folder of the tree, or of the doc's own folder
// (a README names its folder's files relatively), or a program the build
// makes ("bench/roomcast-link"); a stem ("level/edit_history") names its
// .hpp and .cpp.
bool path_exists(const std::string& span, const fs::path& doc_folder) {
  const fs::path build_tree = fs::path(ROOMCAST_SERVER_BIN).parent_path().parent_path();
  std::error_code ec;
  for (const fs::path& base : {source_dir(), doc_folder, build_tree}) {
    if (fs::exists(base / span, ec)) return true;
    for (const char* ext : {".hpp", ".cpp"})
      if (fs::exists(base / (span + ext), ec)) return true;
  }
  return false;
}

TEST(DocDrift, EveryRepositoryPathADocNamesExists) {
  for (const auto& doc : doc_files()) {
    const std::string text = prose(read_file(doc));
    for (const std::string& span : code_spans(text)) {
      if (!names_repo_path(span)) continue;
      EXPECT_TRUE(path_exists(span, doc.parent_path()))
          << fs::relative(doc, source_dir()).string() << " names `" << span << "`, which is not in the tree";
    }
  }
}

// Every key code the page's modules name ('KeyF', 'ArrowUp', 'Escape'...),
// and the word docs/page.md must hold for it.
TEST(DocDrift, EveryKeyThePageBindsIsInPageMd) {
  std::set<std::string> codes;
  const std::regex literal(
      R"('(Key[A-Z]|Digit[0-9]|Arrow(Up|Down|Left|Right)|Space|Shift(Left|Right)?|Escape|Tab|Delete|Backspace|Enter|Home|End|PageUp|PageDown)')");
  for (const auto& e : fs::recursive_directory_iterator(source_dir() / "web" / "js")) {
    if (e.path().extension() != ".js") continue;
    const std::string src = read_file(e.path());
    for (std::sregex_iterator it(src.begin(), src.end(), literal), end; it != end; ++it)
      codes.insert((*it)[1]);
  }
  ASSERT_TRUE(codes.count("KeyW")) << "the key scan found no movement keys";
  const std::string page = read_file(source_dir() / "docs" / "page.md");
  for (const auto& code : codes) {
    std::string word = code;
    if (code.starts_with("Key"))
      word = code.substr(3);
    else if (code.starts_with("Digit"))
      word = code.substr(5);
    else if (code.starts_with("Arrow"))
      word = "arrow";
    else if (code.starts_with("Shift"))
      word = "Shift";
    else if (code == "Escape")
      word = "Esc";
    const bool found = word == "arrow" ? page.find("arrow") != std::string::npos : mentions(page, word);
    EXPECT_TRUE(found) << "the page binds " << code << " and docs/page.md never says " << word;
  }
}

}  // namespace
}  // namespace roomcast::test
