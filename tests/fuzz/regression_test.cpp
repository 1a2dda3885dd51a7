// Every saved fuzz input (fuzz/regressions/<target>/) and every seed
// (fuzz/corpus/<target>/) through the same driver the fuzz target runs: each
// gives a value or an error with a message, and breaks none of the promises
// the driver checks (a broken one aborts the test).
#include "fuzz/drivers.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "tests/test_support.hpp"

namespace roomcast::fuzz {
namespace {

namespace fs = std::filesystem;

std::vector<fs::path> inputs(const std::string& folder, const std::string& target) {
  std::vector<fs::path> files;
  const fs::path dir = test::source_dir() / "fuzz" / folder / target;
  if (!fs::is_directory(dir)) return files;
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.is_regular_file()) files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  return files;
}

std::string read_all(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Runs every file of the target's corpus and regressions; returns how many
// gave a value.
template <class Driver>
std::size_t run_all(const std::string& target, Driver run, std::size_t& total) {
  std::size_t ok = 0;
  total = 0;
  for (const char* folder : {"corpus", "regressions"}) {
    for (const fs::path& file : inputs(folder, target)) {
      SCOPED_TRACE(file.string());
      const outcome o = run(read_all(file));
      if (o.ok)
        ++ok;
      else
        EXPECT_FALSE(o.error.empty());
      ++total;
    }
  }
  return ok;
}

TEST(FuzzRegression, Protocol) {
  std::size_t total = 0;
  const std::size_t ok = run_all("protocol", run_protocol, total);
  // The seeds hold messages of every kind, valid and not.
  EXPECT_GT(total, 20u);
  EXPECT_GT(ok, 10u);
  EXPECT_LT(ok, total);
}

TEST(FuzzRegression, Level) {
  std::size_t total = 0;
  const std::size_t ok = run_all("level", run_level, total);
  EXPECT_GT(total, 5u);
  EXPECT_GT(ok, 2u);
  EXPECT_LT(ok, total);
}

TEST(FuzzRegression, Gltf) {
  std::size_t total = 0;
  const std::size_t ok = run_all("gltf", run_gltf, total);
  EXPECT_GT(total, 5u);
  EXPECT_GE(ok, 3u);  // crate.glb, triangle.gltf, external_buffer.gltf, image_uri.gltf
  EXPECT_LT(ok, total);
  EXPECT_TRUE(run_gltf(read_all(test::source_dir() / "fuzz" / "corpus" / "gltf" / "image_uri.gltf")).ok);
  EXPECT_FALSE(run_gltf(read_all(test::source_dir() / "fuzz" / "corpus" / "gltf" / "climbs_out.gltf")).ok);
}

TEST(FuzzRegression, Obj) {
  std::size_t total = 0;
  const std::size_t ok = run_all("obj", run_obj, total);
  EXPECT_GT(total, 5u);
  EXPECT_GT(ok, 2u);
  EXPECT_LT(ok, total);
}

// The seeds say what they are meant to: a sample of them, by name.
TEST(FuzzRegression, SeedsParseAsIntended) {
  const fs::path corpus = test::source_dir() / "fuzz" / "corpus";
  EXPECT_TRUE(run_protocol(read_all(corpus / "protocol" / "hello")).ok);
  EXPECT_TRUE(run_protocol(read_all(corpus / "protocol" / "add_model")).ok);
  EXPECT_FALSE(run_protocol(read_all(corpus / "protocol" / "bad_json")).ok);
  EXPECT_TRUE(run_level(read_all(corpus / "level" / "full.json")).ok);
  EXPECT_FALSE(run_level(read_all(corpus / "level" / "duplicate_id.json")).ok);
  EXPECT_TRUE(run_obj(read_all(corpus / "obj" / "cube_materials.obj")).ok);
  EXPECT_FALSE(run_obj(read_all(corpus / "obj" / "not_obj.obj")).ok);
}

}  // namespace
}  // namespace roomcast::fuzz
