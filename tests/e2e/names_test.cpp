// One rule per kind of name (level/names.hpp), proven on every entry point
// that takes one: for each input, load_level and save_level over WebSocket,
// POST /api/sessions and --level give one answer with one message, and GET
// /api/levels lists exactly the level files those accept; session names
// likewise on POST /api/sessions and --session; upload names on POST
// /api/assets, with GET /api/assets listing what was stored.

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include <boost/json.hpp>

#include "codecs/image_encoders.hpp"
#include "level/names.hpp"
#include "renderer/image.hpp"
#include "tests/e2e/peer.hpp"
#include "tests/e2e/server_test_support.hpp"

namespace roomcast::server {
namespace {

namespace fs = std::filesystem;
namespace json = boost::json;
using test::http_call;
using test::http_request;
using test::peer;
using test::test_server;
using test::text;
using test::tiny_site;

const std::string nul(1, '\0');
const std::string name_64(64, 'n');
const std::string name_65(65, 'n');

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// The tiny site plus files whose names test the rule: level files with good
// and bad names, an OBJ with an upper-case extension, a symlink out.
struct names_site {
  names_site() {
    const std::string level = read_text(levels() / "default.json");
    for (const std::string& file :
         std::vector<std::string>{"Lab_2-x.json", name_64 + ".json", "my level.json", "a.JSON", "a.b.json",
                                  ".x.json", "sub/lab.json", name_65 + ".json", "default.json.bak"})
      site.dir.write("levels/" + file, level);
    site.dir.write("levels/CUBE.OBJ", read_text(levels() / "cube.obj"));
    site.dir.write("outside/secret.json", level);
    fs::create_symlink(site.dir.path() / "outside" / "secret.json", levels() / "evil.json");
  }
  fs::path levels() const { return site.levels(); }
  tiny_site site;
};

// An entry point's answer to one input: accepted, or refused with the
// protocol's error code and the message after the field's prefix
// ("level: ", "--level: ", ...), which must be the same everywhere.
struct answer {
  bool ok = false;
  std::string code;
  std::string message;
};

std::string after(const std::string& s, const std::string& prefix) {
  const std::size_t at = s.find(prefix);
  return at == std::string::npos ? "(no \"" + prefix + "\" in) " + s : s.substr(at + prefix.size());
}

std::string code_of_status(int status) {
  switch (status) {
    case 400:
      return "invalid_argument";
    case 404:
      return "not_found";
    case 422:
      return "too_large";
    default:
      return "HTTP " + std::to_string(status);
  }
}

answer http_answer(const test::http_reply& r, int created, const std::string& prefix) {
  if (r.status == created) return {true, "", ""};
  json::error_code ec;
  const json::value body = json::parse(r.body, ec);
  const json::value* field = !ec && body.is_object() ? body.as_object().if_contains("error") : nullptr;
  const json::object* error = field ? field->if_object() : nullptr;
  if (!error) return {false, code_of_status(r.status), "(not a JSON error) " + r.body};
  EXPECT_EQ(text(*error, "code"), code_of_status(r.status)) << r.body;
  return {false, code_of_status(r.status), after(text(*error, "message"), prefix)};
}

// An edit's answer: the "applied" or "error" with our seq.
answer edit_answer(peer& a, const std::string& op, const std::string& level, int seq) {
  json::object m{{"type", "edit"}, {"seq", seq}, {"op", op}, {"level", level}};
  // These saves are about the names taken, over levels that may exist.
  if (op == "save_level") m["overwrite"] = true;
  a.send(m);
  for (;;) {
    auto m = a.next_text();
    if (!m) return {false, "no answer", ""};
    const std::string type = text(*m, "type");
    const json::value* re = m->if_contains("re");
    if ((type != "applied" && type != "error") || !re || re->to_number<int>() != seq) continue;
    if (type == "applied") return {true, "", ""};
    return {false, text(*m, "code"), after(text(*m, "message"), "level: ")};
  }
}

answer start_answer(const names_site& s, const std::function<void(server_options&)>& adjust,
                    const std::string& prefix) {
  try {
    test_server srv(s.site, adjust);
    return {true, "", ""};
  } catch (const std::runtime_error& e) {
    return {false, "invalid_argument", after(e.what(), prefix)};
  }
}

// What every entry point must answer: accepted, or refused with the code
// and a message holding `part` (and the same message everywhere).
struct level_case {
  std::string input;
  bool listed_level;  // a level name whose file is there: listed, loaded, saved
  const char* code;   // for a refusal; nullptr when accepted (load, --level, POST)
  const char* part;
  bool missing() const { return code != nullptr && std::string_view(code) == "not_found"; }
};

std::vector<level_case> level_cases() {
  const char* not_a_name = "is not a level name (1..64 of A-Z a-z 0-9 _ -, optionally with \".json\")";
  const char* leaves = "leaves the levels folder";
  return {
      {"default", true, nullptr, ""},
      {"default.json", true, nullptr, ""},
      {"Lab_2-x", true, nullptr, ""},
      {name_64, true, nullptr, ""},
      {"cube.obj", false, nullptr, ""},  // an OBJ as a bare level, as GET /api/assets lists it
      {"CUBE.OBJ", false, nullptr, ""},
      {"my level", false, "invalid_argument", not_a_name},
      {"my level.json", false, "invalid_argument", not_a_name},
      {"a.JSON", false, "invalid_argument", not_a_name},
      {"a", false, "not_found", "no level \"a\""},
      {"a.b", false, "invalid_argument", not_a_name},
      {".x", false, "invalid_argument", not_a_name},
      {"sub/lab", false, "invalid_argument", not_a_name},
      {"sub/lab.json", false, "invalid_argument", not_a_name},
      {name_65, false, "invalid_argument", not_a_name},
      {"default.json.bak", false, "invalid_argument", not_a_name},
      {"../outside/secret", false, "invalid_argument", not_a_name},
      {"/etc/passwd", false, "invalid_argument", not_a_name},
      {"default" + nul, false, "invalid_argument", not_a_name},
      {"", false, "invalid_argument", not_a_name},
      {std::string(5000, 'a'), false, "invalid_argument", not_a_name},
      {"evil", false, "invalid_argument", leaves},
      {"../outside/secret.obj", false, "invalid_argument", leaves},
      {"/etc/x.obj", false, "invalid_argument", "is an absolute path"},
      {"cube" + nul + ".obj", false, "invalid_argument", "contains a NUL byte"},
  };
}

std::string shown(const std::string& input) {
  return json::serialize(json::string(input)).substr(0, 90);
}

void expect_answer(const level_case& c, const answer& got, const char* where) {
  if (!c.code) {
    EXPECT_TRUE(got.ok) << where << " " << shown(c.input) << ": " << got.code << " " << got.message;
    return;
  }
  EXPECT_FALSE(got.ok) << where << " " << shown(c.input) << " was accepted";
  EXPECT_EQ(got.code, c.code) << where << " " << shown(c.input) << ": " << got.message;
  EXPECT_NE(got.message.find(c.part), std::string::npos)
      << where << " " << shown(c.input) << ": " << got.message;
}

std::set<std::string> listed_levels(std::uint16_t port, const std::string& token) {
  std::set<std::string> out;
  const auto r = test::http_call(port, "GET", "/api/levels", "", token);
  const json::value body = json::parse(r.body);
  for (const json::value& l : body.at("levels").as_array()) {
    const std::string name(l.at("name").as_string());
    EXPECT_EQ(std::string(l.at("file").as_string()), name + ".json");
    out.insert(name);
  }
  return out;
}

TEST(Names, ALevelNameGetsOneAnswerAndOneMessageOnEveryEntryPoint) {
  names_site s;
  test_server srv(s.site);
  peer a(srv.port());
  ASSERT_FALSE(a.join(srv.editor_token(), "Ann").empty());
  int seq = 0;
  std::set<std::string> accepted_names;
  std::map<std::string, std::string> load_messages;
  for (const level_case& c : level_cases()) {
    const answer load = edit_answer(a, "load_level", c.input, ++seq);
    expect_answer(c, load, "load_level");
    load_messages[c.input] = load.message;
    const answer post =
        http_answer(http_call(srv.port(), "POST", "/api/sessions",
                              json::serialize(json::object{{"level", c.input}}), srv.admin_token()),
                    201, "level: ");
    expect_answer(c, post, "POST /api/sessions");
    EXPECT_EQ(post.message, load.message) << shown(c.input);
    const answer start = start_answer(
        s, [&](server_options& o) { o.level = c.input; }, "--level: ");
    // A start that fails has no error code, only its message: the same.
    EXPECT_EQ(start.ok, c.code == nullptr) << "--level " << shown(c.input) << ": " << start.message;
    EXPECT_EQ(start.message, load.message) << shown(c.input);
    if (c.listed_level) accepted_names.insert(*level::level_name_of(c.input));
  }
  // What is listed is exactly what was accepted as a level name.
  EXPECT_EQ(listed_levels(srv.port(), srv.editor_token()), accepted_names);

  // save_level takes level names by the same rule, and says the same: an
  // OBJ path is a level to load, never a name to save under.
  for (const level_case& c : level_cases()) {
    const answer save = edit_answer(a, "save_level", c.input, ++seq);
    if (c.listed_level || c.missing()) {
      EXPECT_TRUE(save.ok) << shown(c.input) << ": " << save.message;
      continue;
    }
    EXPECT_FALSE(save.ok) << shown(c.input);
    EXPECT_EQ(save.code, "invalid_argument") << shown(c.input);
    const auto name = level::level_name_of(c.input);
    EXPECT_EQ(save.message, name ? load_messages[c.input] : name.message()) << shown(c.input);
  }
  // A level saved under a new name is listed, and loads by that name.
  accepted_names.insert("a");
  EXPECT_EQ(listed_levels(srv.port(), srv.editor_token()), accepted_names);
  EXPECT_TRUE(edit_answer(a, "load_level", "a", ++seq).ok);
}

struct session_case {
  std::string input;
  bool ok;
};

TEST(Names, ASessionNameGetsOneAnswerAndOneMessageOnEveryEntryPoint) {
  names_site s;
  test_server srv(s.site);
  const std::vector<session_case> cases = {
      {"lab-2", true},
      {"A_b", true},
      {std::string(64, 's'), true},
      {"", false},
      {"a/b", false},
      {"a.b", false},
      {"..", false},
      {"my session", false},
      {"x" + nul, false},
      {std::string(65, 's'), false},
  };
  for (const session_case& c : cases) {
    const answer post =
        http_answer(http_call(srv.port(), "POST", "/api/sessions",
                              json::serialize(json::object{{"level", "default"}, {"session", c.input}}),
                              srv.admin_token()),
                    201, "session: ");
    const answer start = start_answer(
        s, [&](server_options& o) { o.session = c.input; }, "--session: ");
    EXPECT_EQ(post.ok, c.ok) << shown(c.input) << ": " << post.message;
    EXPECT_EQ(start.ok, c.ok) << shown(c.input) << ": " << start.message;
    if (c.ok) continue;
    const std::string rule = *level::check_session_name(c.input);
    EXPECT_EQ(post.message, rule) << shown(c.input);
    EXPECT_EQ(start.message, rule) << shown(c.input);
    EXPECT_NE(rule.find("is not a session name (1..64 of A-Z a-z 0-9 _ -)"), std::string::npos) << rule;
  }
}

std::string percent_encoded(const std::string& s) {
  static constexpr char hex[] = "0123456789ABCDEF";
  std::string out;
  for (char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (std::isalnum(u) || c == '.' || c == '_' || c == '-') {
      out += c;
    } else {
      out += '%';
      out += hex[u >> 4];
      out += hex[u & 15];
    }
  }
  return out;
}

TEST(Names, AnUploadNameGetsTheRuleTheAssetListingFollows) {
  names_site s;
  test_server srv(s.site);
  render::image img(2, 2);
  const auto png = render::encode_png(img);
  ASSERT_TRUE(png);
  const std::string png_bytes(png->begin(), png->end());
  const std::string obj = read_text(s.levels() / "cube.obj");
  struct upload_case {
    std::string name;
    bool ok;
    const std::string* bytes;
  };
  const std::string mtl = "newmtl a\nKd 1 0 0\n";
  const std::vector<upload_case> cases = {
      {"house.obj", true, &obj},
      {"X.OBJ", true, &obj},
      {"t.png", true, &png_bytes},
      {"T.Png", true, &png_bytes},
      {"m.mtl", true, &mtl},
      {"a.b.obj", true, &obj},
      {"my model.obj", false, &obj},
      {".x.obj", false, &obj},
      {"a/b.obj", false, &obj},
      {"../x.obj", false, &obj},
      {"x.gif", false, &png_bytes},
      {"a.JSON", false, &obj},
      {"x" + nul + ".obj", false, &obj},
      {std::string(97, 'n') + ".obj", false, &obj},
      {"", false, &obj},
  };
  std::set<std::string> stored;
  for (const upload_case& c : cases) {
    const auto r = http_call(srv.port(), "POST", "/api/assets?name=" + percent_encoded(c.name), *c.bytes,
                             srv.editor_token());
    const answer got = http_answer(r, 201, "");
    EXPECT_EQ(got.ok, c.ok) << shown(c.name) << ": " << got.message;
    if (got.ok) {
      stored.insert(c.name);
      continue;
    }
    EXPECT_EQ(got.code, "invalid_argument") << shown(c.name);
    const auto rule = level::check_upload_name(c.name);
    ASSERT_TRUE(rule) << shown(c.name);
    EXPECT_EQ(got.message, *rule) << shown(c.name);
  }
  // Every model and texture stored is listed, with its extension in any case;
  // materials are not listed; nothing refused is.
  const json::value listing =
      json::parse(test::http_call(srv.port(), "GET", "/api/assets", "", srv.editor_token()).body);
  std::set<std::string> listed;
  for (const char* kind : {"models", "textures"})
    for (const json::value& v : listing.at(kind).as_array()) {
      const std::string path(v.as_string());
      if (path.starts_with("assets/uploads/")) listed.insert(path.substr(15));
    }
  EXPECT_EQ(listed, (std::set<std::string>{"house.obj", "X.OBJ", "t.png", "T.Png", "a.b.obj"}));
  EXPECT_TRUE(stored.contains("m.mtl"));
  EXPECT_TRUE(fs::is_regular_file(s.levels() / "assets" / "uploads" / "m.mtl"));
}

}  // namespace
}  // namespace roomcast::server
