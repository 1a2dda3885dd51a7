#include "tools/render_tool.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <boost/json.hpp>

#include "renderer/image_io.hpp"
#include "tests/test_support.hpp"

extern char** environ;

namespace roomcast::tools {
namespace {

namespace fs = std::filesystem;
using roomcast::test::temp_dir;

// Two triangles, one unit quad standing on y = 0 and facing +Z.
constexpr const char* quad_obj = "v -0.5 0 0\nv 0.5 0 0\nv 0.5 1 0\nv -0.5 1 0\nf 1 2 3 4\n";

// Two instances of the quad in front of the spawn, which looks toward -Z.
constexpr const char* good_level = R"({"format":"roomcast-level","version":1,"name":"t",
 "models":[{"asset":"quad.obj","position":[-0.6,0,0],"color":"#ff8000"},
           {"asset":"quad.obj","position":[0.6,0,0]}],
 "lights":[{"position":[0,1,2],"power":5}],
 "ambient":0.3,
 "spawn":{"position":[0,0.5,3],"yaw":0,"pitch":0}})";

struct run_result {
  int status = -1;
  std::string out, err;
};

run_result run(const std::vector<std::string>& args) {
  std::ostringstream out, err;
  run_result r;
  r.status = run_render_tool(args, out, err);
  r.out = out.str();
  r.err = err.str();
  return r;
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

// A levels folder holding a good level and one file for each way a level can be bad.
class RenderTool : public ::testing::Test {
 protected:
  RenderTool() {
    dir_.write("quad.obj", quad_obj);
    level_ = dir_.write("level.json", good_level).string();
  }

  std::string file(const std::string& name) const { return (dir_.path() / name).string(); }

  temp_dir dir_;
  std::string level_;
};

boost::json::object parse_line(const std::string& out) {
  EXPECT_FALSE(out.empty());
  EXPECT_EQ(out.back(), '\n');
  EXPECT_EQ(out.find('\n'), out.size() - 1) << "more than one line: " << out;
  boost::system::error_code ec;
  boost::json::value v = boost::json::parse(out, ec);
  EXPECT_FALSE(ec) << ec.message() << " in " << out;
  if (ec || !v.is_object()) return {};
  return v.as_object();
}

TEST_F(RenderTool, PrintsOneJsonLineWithExactlyTheGlrefFields) {
  const auto r = run({level_, "--size", "64x48", "--frames", "3", "--threads", "2"});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.err, "");
  const boost::json::object o = parse_line(r.out);
  std::set<std::string> keys;
  for (const auto& kv : o) keys.insert(std::string(kv.key()));
  EXPECT_EQ(keys, (std::set<std::string>{"renderer", "width", "height", "frames", "triangles", "ms_median",
                                         "ms_min", "ms_p90", "load_ms"}));
  EXPECT_EQ(o.size(), 9u);
  ASSERT_TRUE(o.contains("renderer") && o.at("renderer").is_string());
  EXPECT_EQ(o.at("renderer").as_string(), "roomcast (2 threads)");
  EXPECT_EQ(o.at("width").as_int64(), 64);
  EXPECT_EQ(o.at("height").as_int64(), 48);
  EXPECT_EQ(o.at("frames").as_int64(), 3);
  // Two models of two triangles each.
  EXPECT_EQ(o.at("triangles").as_int64(), 4);
  for (const char* key : {"ms_median", "ms_min", "ms_p90", "load_ms"}) {
    ASSERT_TRUE(o.at(key).is_number()) << key;
    const double v = o.at(key).to_number<double>();
    EXPECT_TRUE(std::isfinite(v) && v >= 0) << key << " = " << v;
  }
  EXPECT_LE(o.at("ms_min").to_number<double>(), o.at("ms_median").to_number<double>());
  EXPECT_LE(o.at("ms_median").to_number<double>(), o.at("ms_p90").to_number<double>());
}

TEST_F(RenderTool, EncodeAddsTheRenderAndEncodeMediansAndTheJpegSize) {
  const auto r = run({level_, "--size", "64x48", "--frames", "3", "--threads", "1", "--encode"});
  ASSERT_EQ(r.status, 0) << r.err;
  const boost::json::object o = parse_line(r.out);
  EXPECT_EQ(o.size(), 13u);
  ASSERT_TRUE(o.contains("jpeg_quality") && o.contains("jpeg_bytes"));
  EXPECT_EQ(o.at("jpeg_quality").as_int64(), 75);
  EXPECT_GT(o.at("jpeg_bytes").as_int64(), 0);
  for (const char* key : {"render_ms_median", "encode_ms_median"}) {
    ASSERT_TRUE(o.contains(key) && o.at(key).is_number()) << key;
    const double v = o.at(key).to_number<double>();
    EXPECT_TRUE(std::isfinite(v) && v >= 0) << key << " = " << v;
    // A frame's time holds both parts.
    EXPECT_LE(v, o.at("ms_median").to_number<double>() + 1e-3) << key;
  }
  const auto q = run({level_, "--size", "16x16", "--encode", "--quality", "40"});
  ASSERT_EQ(q.status, 0) << q.err;
  EXPECT_EQ(parse_line(q.out).at("jpeg_quality").as_int64(), 40);
}

TEST_F(RenderTool, OneThreadIsNamedInTheSingular) {
  const auto r = run({level_, "--size", "16x16", "--threads", "1"});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(parse_line(r.out).at("renderer").as_string(), "roomcast (1 thread)");
}

TEST_F(RenderTool, BareObjRendersAsTheBareObjLevel) {
  const auto r = run({file("quad.obj"), "--size", "32x24"});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(parse_line(r.out).at("triangles").as_int64(), 2);
}

TEST_F(RenderTool, OutPngWritesAPngOfTheRequestedSize) {
  const std::string png = file("frame.png");
  const auto r = run({level_, "--size", "64x48", "--out", png});
  ASSERT_EQ(r.status, 0) << r.err;
  auto img = render::read_png(png);
  ASSERT_TRUE(img.ok()) << img.message();
  EXPECT_EQ(img->width, 64);
  EXPECT_EQ(img->height, 48);
  // The orange quad is left of centre, the white one right of it, both on the background.
  const std::uint8_t* background = img->pixel(0, 0);
  const std::uint8_t* orange = img->pixel(23, 24);
  const std::uint8_t* white = img->pixel(40, 24);
  EXPECT_GT(orange[0], background[0]);
  EXPECT_GT(orange[0], orange[2] + 50);
  EXPECT_GT(white[2], background[2]);
  EXPECT_NEAR(white[0], white[2], 10);
}

TEST_F(RenderTool, OutJpgWritesAJpegOfTheRequestedSize) {
  const std::string jpg = file("frame.jpg");
  const auto r = run({level_, "--size", "64x48", "--out", jpg, "--quality", "80"});
  ASSERT_EQ(r.status, 0) << r.err;
  auto bytes = render::read_file(jpg, 1 << 20);
  ASSERT_TRUE(bytes.ok()) << bytes.message();
  ASSERT_GE(bytes->size(), 2u);
  EXPECT_EQ((*bytes)[0], 0xFF);
  EXPECT_EQ((*bytes)[1], 0xD8);
  auto img = render::decode_jpeg(*bytes);
  ASSERT_TRUE(img.ok()) << img.message();
  EXPECT_EQ(img->width, 64);
  EXPECT_EQ(img->height, 48);
}

TEST_F(RenderTool, CameraReplacesTheSpawn) {
  const std::string spawn_png = file("spawn.png"), away_png = file("away.png");
  const std::string same_png = file("same.png");
  ASSERT_EQ(run({level_, "--size", "64x48", "--out", spawn_png}).status, 0);
  // The spawn written out again: the same picture.
  ASSERT_EQ(run({level_, "--size", "64x48", "--camera", "0,0.5,3,0,0", "--out", same_png}).status, 0);
  // Turned around, the quads are behind the camera.
  ASSERT_EQ(run({level_, "--size", "64x48", "--camera", "0,0.5,3,180,0", "--out", away_png}).status, 0);
  auto spawn = render::read_png(spawn_png), same = render::read_png(same_png),
       away = render::read_png(away_png);
  ASSERT_TRUE(spawn.ok() && same.ok() && away.ok());
  EXPECT_EQ(spawn->rgba, same->rgba);
  EXPECT_NE(spawn->rgba, away->rgba);
}

// One bad invocation: its arguments ("@" stands for the levels folder) and
// what the message must name.
struct bad_case {
  const char* name;
  std::vector<std::string> args;
  std::vector<std::string> message_names;
};

void PrintTo(const bad_case& c, std::ostream* os) {
  *os << c.name;
}

class RenderToolBadInput : public ::testing::TestWithParam<bad_case> {
 protected:
  RenderToolBadInput() {
    dir_.write("quad.obj", quad_obj);
    dir_.write("level.json", good_level);
    dir_.write("broken.json", "{\n  \"models\": [\n    {,\n  ]\n}\n");
    dir_.write("missing_asset.json", R"({"models":[{"asset":"missing.obj"}]})");
    dir_.write("escape.json", R"({"models":[{"asset":"../x.obj"}]})");
    dir_.write("garbage.obj", "this is not\n\x01\x02 an OBJ file\n");
    // What "../x.obj" would reach, so that only the folder rule refuses it.
    dir_.write("x.obj", quad_obj);
  }
  std::vector<std::string> args() const {
    std::vector<std::string> a;
    for (const auto& arg : GetParam().args)
      a.push_back(arg.starts_with("@/") ? (dir_.path() / arg.substr(2)).string() : arg);
    return a;
  }
  temp_dir dir_;
};

TEST_P(RenderToolBadInput, ExitsTwoWithAMessageNamingTheProblem) {
  const auto r = run(args());
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.out, "");
  EXPECT_TRUE(r.err.starts_with("roomcast-render: error: ")) << r.err;
  for (const auto& part : GetParam().message_names) EXPECT_TRUE(contains(r.err, part)) << r.err;
}

const std::string lvl = "@/level.json";

INSTANTIATE_TEST_SUITE_P(
    RenderTool, RenderToolBadInput,
    ::testing::Values(
        bad_case{"UnknownOption", {lvl, "--bogus"}, {"--bogus"}},
        bad_case{"SizeZero", {lvl, "--size", "0x10"}, {"--size", "0x10"}},
        bad_case{"SizeNotWxH", {lvl, "--size", "abc"}, {"--size", "abc"}},
        bad_case{"SizeTooLarge", {lvl, "--size", "20000x10"}, {"--size", "20000x10"}},
        bad_case{"SizeMissingHeight", {lvl, "--size", "10x"}, {"--size"}},
        bad_case{"FramesZero", {lvl, "--frames", "0"}, {"--frames"}},
        bad_case{"ThreadsNegative", {lvl, "--threads", "-1"}, {"--threads"}},
        bad_case{"QualityOutOfRange", {lvl, "--quality", "101"}, {"--quality"}},
        bad_case{"CameraTooFewNumbers", {lvl, "--camera", "1,2"}, {"--camera", "5"}},
        bad_case{"CameraNaN", {lvl, "--camera", "1,2,3,4,nan"}, {"--camera", "nan"}},
        bad_case{"CameraTrailingComma", {lvl, "--camera", "1,2,3,4,5,"}, {"--camera"}},
        bad_case{"CameraEmptyNumber", {lvl, "--camera", "1,,3,4,5"}, {"--camera"}},
        bad_case{"CameraEmpty", {lvl, "--camera", ""}, {"--camera"}},
        bad_case{"MissingLevel", {"--size", "64x48"}, {"level"}},
        bad_case{"LevelDoesNotExist", {"@/nope.json"}, {"nope.json", "no such file"}},
        bad_case{"BrokenLevelJsonNamesTheLine", {"@/broken.json"}, {"broken.json:3:", "invalid JSON"}},
        bad_case{"MissingAssetNamesTheField", {"@/missing_asset.json"}, {"models[0].asset", "missing.obj"}},
        bad_case{"AssetLeavingTheRoot", {"@/escape.json"}, {"models[0].asset", "\"../x.obj\" leaves"}},
        bad_case{"GarbageObj", {"@/garbage.obj"}, {"garbage.obj"}},
        bad_case{
            "OutUnknownExtension", {lvl, "--size", "8x8", "--out", "@/frame.bmp"}, {"frame.bmp", ".bmp"}},
        bad_case{"OutIntoMissingFolder",
                 {lvl, "--size", "8x8", "--out", "@/no-such-folder/frame.png"},
                 {"no-such-folder/frame.png", "no such folder"}}),
    [](const ::testing::TestParamInfo<bad_case>& info) { return std::string(info.param.name); });

TEST_F(RenderTool, RootOptionBoundsAssetPathsInsteadOfTheLevelsFolder) {
  dir_.write("levels/sub.json", R"({"models":[{"asset":"../quad.obj"}]})");
  const std::string sub = file("levels/sub.json");
  const auto refused = run({sub, "--size", "8x8"});
  EXPECT_EQ(refused.status, 2);
  EXPECT_TRUE(contains(refused.err, "models[0].asset")) << refused.err;
  const auto allowed = run({sub, "--size", "8x8", "--root", dir_.path().string()});
  ASSERT_EQ(allowed.status, 0) << allowed.err;
  EXPECT_EQ(parse_line(allowed.out).at("triangles").as_int64(), 2);
}

TEST_F(RenderTool, LoaderWarningsGoToErrAndTheRunSucceeds) {
  dir_.write("warn.obj", std::string("mtllib not-there.mtl\n") + quad_obj);
  const auto r = run({file("warn.obj"), "--size", "8x8"});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(contains(r.err, "roomcast-render: warning: ")) << r.err;
  EXPECT_TRUE(contains(r.err, "not-there.mtl")) << r.err;
  parse_line(r.out);
}

// The built binary, run as a user would: exit status and streams.
struct process_result {
  int status = -1;
  std::string out, err;
};

std::string read_all(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

process_result run_binary(const std::vector<std::string>& args, const temp_dir& dir) {
  const fs::path out_path = dir.path() / "stdout.txt", err_path = dir.path() / "stderr.txt";
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, 2, err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<std::string> all{ROOMCAST_RENDER_TOOL};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int spawned = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  process_result r;
  if (spawned != 0) {
    ADD_FAILURE() << "cannot start " << ROOMCAST_RENDER_TOOL << ": " << std::strerror(spawned);
    return r;
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = read_all(out_path);
  r.err = read_all(err_path);
  return r;
}

TEST_F(RenderTool, BinaryExitsTwoWithEmptyStdoutOnABadArgumentAndZeroWithOneJsonLine) {
  temp_dir io;
  const auto bad = run_binary({level_, "--size", "0x10"}, io);
  EXPECT_EQ(bad.status, 2);
  EXPECT_EQ(bad.out, "");
  EXPECT_TRUE(contains(bad.err, "--size")) << bad.err;

  const auto good = run_binary({level_, "--size", "64x48", "--frames", "2"}, io);
  ASSERT_EQ(good.status, 0) << good.err;
  const boost::json::object o = parse_line(good.out);
  ASSERT_TRUE(o.contains("frames"));
  EXPECT_EQ(o.at("frames").as_int64(), 2);
  EXPECT_EQ(o.at("triangles").as_int64(), 4);
}

}  // namespace
}  // namespace roomcast::tools
