// Golden-image tests: the views of tests/golden/views.txt rendered by the
// project's renderer and compared with glref's renders of them (the PNGs
// beside the manifest, written by tests/golden/regenerate.sh).
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include <glm/geometric.hpp>

#include "codecs/image_encoders.hpp"
#include "level/scene_builder.hpp"
#include "renderer/image_compare.hpp"
#include "renderer/image_io.hpp"
#include "renderer/rasterizer.hpp"
#include "tests/test_support.hpp"

namespace roomcast::render {
namespace {

namespace fs = std::filesystem;

// The acceptance measures, as glref compare computes them
// (docs/rendering.md): frames with a textured model get the looser bounds
// of "Textures on models", since filtering differs a little between
// implementations, and frames with shadows those of "Shadows", since a
// shadow map puts a shadow's edge within a texel of the exact one.
struct thresholds {
  double min_psnr_db;
  double max_pct_pixels_over_16;
};
constexpr thresholds untextured_bounds{35.0, 0.5};
constexpr thresholds textured_bounds{32.0, 1.0};
constexpr thresholds shadowed_bounds{30.0, 1.5};
constexpr int render_threads = 2;

bool within(const image_difference& d, const thresholds& t) {
  return d.psnr_db >= t.min_psnr_db && d.pct_pixels_over_16 <= t.max_pct_pixels_over_16;
}

bool within_thresholds(const image_difference& d) {
  return within(d, untextured_bounds);
}

std::string describe(const image_difference& d, const thresholds& t = untextured_bounds) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(3) << "psnr_db " << d.psnr_db << " (need >= " << t.min_psnr_db
    << "), pct_pixels_over_16 " << d.pct_pixels_over_16 << " (need <= " << t.max_pct_pixels_over_16
    << "), max_abs " << d.max_abs << ", mean_abs " << std::setprecision(6) << d.mean_abs;
  return s.str();
}

fs::path golden_dir() {
  return test::source_dir() / "tests/golden";
}

// One line of the manifest. A line that cannot be read still becomes a view,
// with `problem` set, so that its test fails and says why instead of the
// whole suite vanishing.
struct golden_view {
  std::string name;
  std::string level;  // as written: models:FILE or repo:PATH
  int width = 0;
  int height = 0;
  std::optional<camera> cam;  // empty: the level's spawn
  std::string where;          // views.txt:LINE, for messages
  std::string problem;
};

// GoogleTest prints a parameter with this when a test fails; the default
// would dump the struct's bytes.
void PrintTo(const golden_view& v, std::ostream* os) {
  *os << v.name << " (" << v.where << ")";
}

bool parse_size(const std::string& text, int& w, int& h) {
  const auto x = text.find('x');
  if (x == std::string::npos) return false;
  char* end = nullptr;
  errno = 0;
  const long pw = std::strtol(text.c_str(), &end, 10);
  if (end != text.c_str() + x || errno != 0) return false;
  const long ph = std::strtol(text.c_str() + x + 1, &end, 10);
  if (*end != '\0' || errno != 0) return false;
  if (pw < 1 || ph < 1 || pw > 8192 || ph > 8192) return false;
  w = int(pw);
  h = int(ph);
  return true;
}

std::optional<camera> parse_camera(const std::string& text) {
  std::vector<float> v;
  std::stringstream ss(text);
  std::string part;
  while (std::getline(ss, part, ',')) {
    char* end = nullptr;
    const float f = std::strtof(part.c_str(), &end);
    if (part.empty() || *end != '\0') return std::nullopt;
    v.push_back(f);
  }
  if (v.size() != 5) return std::nullopt;
  return camera{{v[0], v[1], v[2]}, v[3], v[4]};
}

bool valid_test_name(const std::string& name) {
  if (name.empty()) return false;
  for (char c : name)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_') return false;
  return true;
}

// The one view that stands for a manifest that cannot be used at all.
std::vector<golden_view> manifest_problem(const fs::path& path, std::string problem) {
  golden_view v;
  v.name = "manifest";
  v.where = path.string();
  v.problem = std::move(problem);
  return {v};
}

std::vector<golden_view> read_manifest() {
  const fs::path path = golden_dir() / "views.txt";
  std::ifstream in(path);
  if (!in) return manifest_problem(path, "cannot read the manifest");
  std::vector<golden_view> views;
  std::set<std::string> names;
  std::string line;
  for (int line_no = 1; std::getline(in, line); ++line_no) {
    if (const auto hash = line.find('#'); hash != std::string::npos) line.erase(hash);
    std::istringstream fields(line);
    golden_view v;
    std::string size, cam, extra;
    if (!(fields >> v.name)) continue;
    fields >> v.level >> size >> cam >> extra;
    v.where = "views.txt:" + std::to_string(line_no);
    if (!valid_test_name(v.name) || names.count(v.name)) {
      v.problem = "the name \"" + v.name + "\" is not a new [A-Za-z0-9_]+ name";
      v.name = "line_" + std::to_string(line_no);
    } else if (size.empty() || !extra.empty()) {
      v.problem = "expected: name level WxH [camera]";
    } else if (v.level.rfind("models:", 0) != 0 && v.level.rfind("repo:", 0) != 0) {
      v.problem = "the level must start with models: or repo:, got \"" + v.level + "\"";
    } else if (!parse_size(size, v.width, v.height)) {
      v.problem = "the size must be WxH, got \"" + size + "\"";
    } else if (!cam.empty() && cam != "-") {
      v.cam = parse_camera(cam);
      if (!v.cam) v.problem = "the camera must be x,y,z,yaw,pitch or -, got \"" + cam + "\"";
    }
    names.insert(v.name);
    views.push_back(std::move(v));
  }
  if (views.empty()) return manifest_problem(path, "no views");
  return views;
}

// A view as the project renders it, and the bounds it is held to.
struct rendered_view {
  image frame;
  thresholds bounds;
};

// Changes a scene before it is drawn: the tests that show the thresholds
// catch a wrong texture path draw with one.
using scene_change = std::function<void(scene&)>;

// A view's level ending in this is drawn with shadows, as glref --shadows
// draws it, whatever the level file says.
constexpr std::string_view shadows_suffix = "+shadows";

// Loads the view's level as the server would and renders it without sprites
// (glref does not draw them). Fails the current test and returns nothing when
// the level cannot be loaded.
std::optional<rendered_view> render_view(const golden_view& v, const scene_change& change = {}) {
  fs::path file, root;
  std::string level = v.level;
  const bool with_shadows = level.ends_with(shadows_suffix);
  if (with_shadows) level.resize(level.size() - shadows_suffix.size());
  if (level.rfind("models:", 0) == 0) {
    file = test::models_dir() / level.substr(7);
    root = file.parent_path();
  } else {
    file = test::source_dir() / level.substr(5);
    root = test::source_dir() / "levels";
  }
  level::asset_store assets(root);
  auto opened = level::open_level(file, assets);
  if (!opened) {
    ADD_FAILURE() << v.where << ": " << opened.message();
    return std::nullopt;
  }
  auto built = level::build_scene(opened->level, opened->level_dir, assets);
  if (!built) {
    ADD_FAILURE() << v.where << ": " << file.string() << ": " << built.message();
    return std::nullopt;
  }
  built->scene.sprites.clear();
  if (with_shadows) built->scene.shadows = true;
  const bool textured = std::any_of(built->scene.models.begin(), built->scene.models.end(),
                                    [](const model_instance& m) { return m.mesh && m.mesh->textured(); });

  // The bounds are the right render's: a change that turns shadows off is
  // still held to the shadowed view's.
  const thresholds bounds = built->scene.shadows ? shadowed_bounds
                            : textured           ? textured_bounds
                                                 : untextured_bounds;
  if (change) change(built->scene);

  render_context ctx(render_threads);
  rendered_view out{image(v.width, v.height), bounds};
  render_frame(built->scene, v.cam.value_or(built->spawn), {&out.frame, nullptr}, ctx);
  return out;
}

std::optional<image> read_golden(const std::string& name) {
  const fs::path path = golden_dir() / (name + ".png");
  auto golden = read_png(path);
  if (!golden) {
    ADD_FAILURE() << golden.message() << " (tests/golden/regenerate.sh writes the golden images)";
    return std::nullopt;
  }
  return std::move(*golden);
}

// Where a failing view's images go: outside the checkout, so a failed run
// leaves nothing to commit by mistake.
fs::path failure_dir() {
  return fs::path(::testing::TempDir()) / "roomcast-golden";
}

class GoldenView : public ::testing::TestWithParam<golden_view> {};

TEST_P(GoldenView, MatchesGlref) {
  const golden_view& v = GetParam();
  if (!v.problem.empty()) FAIL() << v.where << ": " << v.problem;
  const auto view = render_view(v);
  if (!view) return;
  const image* rendered = &view->frame;
  const thresholds& bounds = view->bounds;
  const auto golden = read_golden(v.name);
  if (!golden) return;
  ASSERT_EQ(golden->width, v.width) << v.name << ".png does not have the size of " << v.where;
  ASSERT_EQ(golden->height, v.height) << v.name << ".png does not have the size of " << v.where;

  // A is the reference, as in `glref compare golden.png rendered.png`.
  const auto diff = compare_images(*golden, *rendered);
  ASSERT_TRUE(diff.ok()) << diff.message();
  std::cout << "[ measures ] " << v.name << ": " << describe(*diff, bounds) << "\n";
  RecordProperty("psnr_db", std::to_string(diff->psnr_db));
  RecordProperty("pct_pixels_over_16", std::to_string(diff->pct_pixels_over_16));
  RecordProperty("max_abs", diff->max_abs);
  if (within(*diff, bounds)) return;

  std::error_code ec;
  fs::create_directories(failure_dir(), ec);
  const fs::path rendered_png = failure_dir() / (v.name + ".rendered.png");
  const fs::path diff_png = failure_dir() / (v.name + ".diff.png");
  const auto wrote_rendered = write_image(rendered_png, *rendered);
  const auto wrote_diff = write_image(diff_png, difference_image(*golden, *rendered));
  ADD_FAILURE() << v.name << " (" << v.level << ", " << v.where << ") differs from glref's "
                << (golden_dir() / (v.name + ".png")).string() << ": " << describe(*diff, bounds) << "\n"
                << "  rendered:   "
                << (wrote_rendered ? fs::absolute(rendered_png).string() : wrote_rendered.message()) << "\n"
                << "  difference: " << (wrote_diff ? fs::absolute(diff_png).string() : wrote_diff.message())
                << " (red: 1..16, yellow to white: more)";
}

INSTANTIATE_TEST_SUITE_P(Golden, GoldenView, ::testing::ValuesIn(read_manifest()),
                         [](const ::testing::TestParamInfo<golden_view>& info) { return info.param.name; });

const golden_view* find_view(const std::vector<golden_view>& views, const std::string& name) {
  for (const auto& v : views)
    if (v.name == name && v.problem.empty()) return &v;
  return nullptr;
}

// `img` moved right by `dx` pixels, the uncovered columns in `fill`.
image shifted(const image& img, int dx, const std::uint8_t* fill) {
  image out(img.width, img.height);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const std::uint8_t* src = x - dx >= 0 && x - dx < img.width ? img.pixel(x - dx, y) : fill;
      std::copy(src, src + 4, out.pixel(x, y));
    }
  return out;
}

// The thresholds are not so loose that every image passes: a render that is
// right but a few pixels off, or of another view, must fail them.
TEST(GoldenThresholds, RejectAShiftedRender) {
  const auto views = read_manifest();
  const golden_view* bunny = find_view(views, "bunny");
  ASSERT_NE(bunny, nullptr) << "views.txt has no view \"bunny\"";
  const auto view = render_view(*bunny);
  if (!view) return;
  const image* rendered = &view->frame;
  const auto golden = read_golden(bunny->name);
  if (!golden) return;

  const auto same = compare_images(*golden, *rendered);
  ASSERT_TRUE(same.ok()) << same.message();
  EXPECT_TRUE(within_thresholds(*same)) << describe(*same);

  const auto moved = compare_images(*golden, shifted(*rendered, 3, rendered->pixel(0, 0)));
  ASSERT_TRUE(moved.ok()) << moved.message();
  std::cout << "[ measures ] bunny shifted by 3 pixels: " << describe(*moved) << "\n";
  EXPECT_FALSE(within_thresholds(*moved)) << "a 3-pixel shift passes: " << describe(*moved);
}

TEST(GoldenThresholds, RejectAnotherView) {
  const auto views = read_manifest();
  const golden_view* teapot = find_view(views, "teapot");
  const golden_view* back = find_view(views, "teapot_back");
  ASSERT_NE(teapot, nullptr) << "views.txt has no view \"teapot\"";
  ASSERT_NE(back, nullptr) << "views.txt has no view \"teapot_back\"";
  ASSERT_EQ(teapot->width, back->width);
  ASSERT_EQ(teapot->height, back->height);
  const auto view = render_view(*back);
  if (!view) return;
  const image* rendered = &view->frame;
  const auto golden = read_golden(teapot->name);
  if (!golden) return;

  const auto d = compare_images(*golden, *rendered);
  ASSERT_TRUE(d.ok()) << d.message();
  std::cout << "[ measures ] teapot_back against teapot: " << describe(*d) << "\n";
  EXPECT_FALSE(within_thresholds(*d)) << "teapot_back's render passes as teapot: " << describe(*d);
}

// The textured bounds are not so loose that a wrong texture path passes: v
// running from the image's top, coordinates clamped instead of repeated, or
// sampling without mipmaps each fail them on a view where the mistake shows.

// Every textured mesh of the scene replaced by a copy that `edit` changed.
void change_textured_meshes(scene& s, const std::function<void(mesh&)>& edit) {
  std::map<const mesh*, std::shared_ptr<const mesh>> copies;
  for (model_instance& m : s.models) {
    if (!m.mesh || !m.mesh->textured()) continue;
    auto& copy = copies[m.mesh.get()];
    if (!copy) {
      auto changed = std::make_shared<mesh>(*m.mesh);
      edit(*changed);
      copy = std::move(changed);
    }
    m.mesh = copy;
  }
}

// Every texture of the scene's meshes replaced by a copy that `edit` changed.
scene_change change_textures(std::function<void(texture&)> edit) {
  return [edit = std::move(edit)](scene& s) {
    change_textured_meshes(s, [&](mesh& m) {
      for (auto& t : m.material_textures) {
        if (!t) continue;
        auto changed = std::make_shared<texture>(*t);
        edit(*changed);
        t = std::move(changed);
      }
    });
  };
}

void expect_wrong_render_fails(const std::string& name, const scene_change& change, const std::string& what) {
  const auto views = read_manifest();
  const golden_view* v = find_view(views, name);
  ASSERT_NE(v, nullptr) << "views.txt has no view \"" << name << "\"";
  const auto right = render_view(*v);
  const auto wrong = render_view(*v, change);
  if (!right || !wrong) return;
  const auto golden = read_golden(v->name);
  if (!golden) return;
  ASSERT_NE(right->bounds.min_psnr_db, untextured_bounds.min_psnr_db)
      << name << " is neither a textured nor a shadowed view";

  const thresholds& bounds = right->bounds;
  const auto same = compare_images(*golden, right->frame);
  ASSERT_TRUE(same.ok()) << same.message();
  EXPECT_TRUE(within(*same, bounds)) << describe(*same, bounds);
  const auto d = compare_images(*golden, wrong->frame);
  ASSERT_TRUE(d.ok()) << d.message();
  std::cout << "[ measures ] " << name << " with " << what << ": " << describe(*d, bounds) << "\n";
  EXPECT_FALSE(within(*d, bounds)) << name << " with " << what << " passes: " << describe(*d, bounds);
}

// A wrong render: every textured mesh's v upside down.
void flip_v(scene& s) {
  change_textured_meshes(s, [](mesh& m) {
    for (auto& uv : m.uvs) uv.y = 1.0f - uv.y;
  });
}

TEST(GoldenThresholds, RejectAFlippedV) {
  expect_wrong_render_fails("spot_textured", flip_v, "v flipped");
}

TEST(GoldenThresholds, RejectClampingInsteadOfRepeating) {
  expect_wrong_render_fails("floor_above",
                            change_textures([](texture& t) { t.wrap = texture::wrap_mode::clamp_to_edge; }),
                            "coordinates clamped to the edge");
}

TEST(GoldenThresholds, RejectSamplingWithoutMipmaps) {
  expect_wrong_render_fails("floor_grazing", change_textures([](texture& t) { t.levels.resize(1); }),
                            "no mipmaps");
}

// The same for the default level's textures: its painting upside down, and
// its floor tiles clamped instead of repeated.
TEST(GoldenThresholds, RejectTheDefaultLevelsPaintingFlipped) {
  expect_wrong_render_fails("level_painting", flip_v, "v flipped");
}

TEST(GoldenThresholds, RejectTheDefaultLevelsFloorClamped) {
  expect_wrong_render_fails("level_floor",
                            change_textures([](texture& t) { t.wrap = texture::wrap_mode::clamp_to_edge; }),
                            "coordinates clamped to the edge");
}

// The shadowed bounds are not so loose that a render without shadows, or
// with its shadows 10 cm off, passes. Turning the sun so that a shadow 1 m
// below its caster moves 10 cm shifts the shadows by 10 cm and the lighting
// barely. (Where shadows are a small part of the picture, as in the default
// level's room views, a 10 cm shift stays within the bounds: they catch it
// where a shadow's edge is much of the view, as in spot_sun_shadow.)
void no_shadows(scene& s) {
  s.shadows = false;
}
void lights_moved_10_cm(scene& s) {
  for (point_light& l : s.lights) l.position += glm::vec3(0.1f, 0.0f, 0.0f);
  if (s.sun) {
    // The sun's shadows move 10 cm on a surface 1 m below their caster.
    const glm::vec3 d = glm::normalize(s.sun->direction);
    s.sun->direction = d + glm::vec3(0.1f, 0.0f, 0.0f) * std::abs(d.y);
  }
}

TEST(GoldenThresholds, RejectTheCornellBoxWithoutShadows) {
  expect_wrong_render_fails("cornell_light", no_shadows, "shadows off");
}
TEST(GoldenThresholds, RejectSpotUnderTheSunWithoutShadows) {
  expect_wrong_render_fails("spot_sun", no_shadows, "shadows off");
}
TEST(GoldenThresholds, RejectSpotUnderTheSunWithShadowsShifted) {
  expect_wrong_render_fails("spot_sun_shadow", lights_moved_10_cm, "shadows shifted by 10 cm");
}
TEST(GoldenThresholds, RejectTheDefaultLevelsDoorwayWithoutShadows) {
  expect_wrong_render_fails("level_doorway", no_shadows, "shadows off");
}
}  // namespace
}  // namespace roomcast::render
