#include "server/session/scene_publisher.hpp"

#include <gtest/gtest.h>

#include "level/scene_builder.hpp"

namespace roomcast::server {
namespace {

// A connection that keeps the last scene it was handed.
struct scene_client : session_client {
  void deliver_text(std::shared_ptr<const std::string>, bool) override {}
  void deliver_scene(std::shared_ptr<const scene_snapshot> s) override {
    last = std::move(s);
    ++scenes;
  }
  void disconnect(end_code) override {}
  std::shared_ptr<const scene_snapshot> last;
  int scenes = 0;
};

// A level of one model and one sprite walking along x, its scene without meshes.
class ScenePublisher : public ::testing::Test {
 protected:
  ScenePublisher() {
    level::model_doc m;
    m.id = "m1";
    level_.models = {m};
    level::sprite_doc s;
    s.id = "s1";
    s.target = level::vec3{4, 0, 0};
    s.speed = 1;
    level_.sprites = {s};
    scene_.models.resize(1);
    scene_.sprites.resize(1);
    tracks_ = {make_track(s)};
  }
  participant& join(std::shared_ptr<session_client> c) {
    return *roster_
                .join({"Ann", participant_role::editor, c, {}}, {}, [](const std::string&) { return true; })
                .who;
  }

  level::level_doc level_;
  render::scene scene_;
  std::vector<sprite_track> tracks_;
  participants roster_;
};

TEST_F(ScenePublisher, EveryPublicationIsANewVersionForEveryLiveClient) {
  scene_publisher pub(scene_, level_);
  EXPECT_EQ(pub.current()->version, 1u);
  EXPECT_EQ(pub.current()->model_ids, (std::vector<std::string>{"m1"}));
  auto a = std::make_shared<scene_client>();
  join(a);
  pub.publish(roster_, tracks_);
  EXPECT_EQ(a->scenes, 1);
  EXPECT_EQ(a->last, pub.current());
  EXPECT_EQ(a->last->version, 2u);
  pub.publish(render::scene{}, level::level_doc{}, 7, roster_, {});
  EXPECT_EQ(a->last->version, 3u);
  EXPECT_EQ(a->last->level_generation, 7u);
  EXPECT_TRUE(a->last->model_ids.empty());
}

TEST_F(ScenePublisher, APublicationShowsSelectionsAvatarsAndWhereSpritesWalk) {
  scene_publisher pub(scene_, level_);
  auto a = std::make_shared<scene_client>();
  participant& ann = join(a);
  ann.selection = "s1";
  ann.camera.position = {1, 2, 3};
  advance(tracks_[0], 2);
  pub.publish(roster_, tracks_);
  const std::shared_ptr<const scene_snapshot> first = a->last;  // held, as a frame in flight holds it
  const scene_snapshot& s = *first;
  ASSERT_EQ(s.selections.size(), 1u);
  EXPECT_EQ(s.selections[0].client_id, "c1");
  EXPECT_EQ(s.selections[0].mark.id, level::sprite_id_bit | 1u);
  ASSERT_EQ(s.avatars.size(), 1u);
  EXPECT_EQ(s.avatars[0].camera.position, (level::vec3{1, 2, 3}));
  EXPECT_EQ(s.scene.sprites[0].position.x, 2.0f);
  ann.selection.reset();
  pub.publish(roster_, tracks_);
  EXPECT_TRUE(a->last->selections.empty());
  EXPECT_EQ(s.selections.size(), 1u) << "a published snapshot never changes";
}

TEST_F(ScenePublisher, EverySelectedModelAndSpriteIsMarkedTheFirstFirst) {
  scene_publisher pub(scene_, level_);
  auto a = std::make_shared<scene_client>();
  participant& ann = join(a);
  set_selection(ann, {"s1", "l1", "m1"});  // a light has no mark
  pub.publish(roster_, tracks_);
  const auto& marks = a->last->selections;
  ASSERT_EQ(marks.size(), 2u);
  EXPECT_EQ(marks[0].mark.id, level::sprite_id_bit | 1u);
  EXPECT_EQ(marks[1].mark.id, 1u);
  EXPECT_EQ(marks[1].client_id, "c1");
  EXPECT_EQ(ann.selection, "s1");
  EXPECT_EQ(selected(ann), (std::vector<std::string>{"s1", "l1", "m1"}));
}

}  // namespace
}  // namespace roomcast::server
