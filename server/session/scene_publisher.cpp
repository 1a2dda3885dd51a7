#include "server/session/scene_publisher.hpp"

#include "collision/walker.hpp"
#include "level/scene_builder.hpp"
#include "server/session/camera_rig.hpp"

namespace roomcast::server {
namespace {

// A participant's colour as frames draw it; orange if it cannot be read.
level::rgb color_of(const participant& p) {
  return level::parse_hex_color(p.color).value_or(level::rgb{255, 160, 0});
}

// A snapshot of `scene` naming `level`'s objects, one version after
// `version`, with `collision` brought up to date with its models.
std::shared_ptr<scene_snapshot> make_snapshot(render::scene scene, const level::level_doc& level,
                                              std::uint64_t version,
                                              const std::shared_ptr<collision::world>& collision) {
  collision->sync(scene);
  auto s = std::make_shared<scene_snapshot>();
  s->collision = collision;
  s->scene = std::move(scene);
  s->version = version + 1;
  s->spawn = level.spawn;
  for (const level::model_doc& m : level.models) s->model_ids.push_back(m.id);
  for (const level::sprite_doc& sp : level.sprites) s->sprite_ids.push_back(sp.id);
  for (const level::light_doc& l : level.lights) s->light_ids.push_back(l.id);
  const auto frozen = [&](const auto& docs, std::uint32_t bits) {
    for (std::size_t i = 0; i < docs.size(); ++i)
      if (docs[i].frozen) s->frozen.push_back(bits | std::uint32_t(i + 1));
  };
  frozen(level.models, 0);
  frozen(level.sprites, level::sprite_id_bit);
  frozen(level.lights, render::light_id_bit);
  return s;
}

}  // namespace

scene_publisher::scene_publisher(render::scene scene, const level::level_doc& level) {
  current_ = make_snapshot(std::move(scene), level, 0, collision_);
}

std::optional<std::string> scene_publisher::spawn_warning() const {
  const level::vec3& p = current_->spawn.position;
  const glm::dvec3 feet(p[0], p[1] - eye_height, p[2]);
  if (collision::fits(*collision_, feet)) return std::nullopt;
  return "the spawn is inside geometry: walkers start on the nearest free spot";
}

void scene_publisher::publish(const participants& who, const std::vector<sprite_track>& tracks) {
  auto next = std::make_shared<scene_snapshot>(*current_);
  ++next->version;
  send(std::move(next), who, tracks);
}

void scene_publisher::publish(render::scene scene, const level::level_doc& level,
                              std::uint64_t level_generation, const participants& who,
                              const std::vector<sprite_track>& tracks) {
  auto next = make_snapshot(std::move(scene), level, current_->version, collision_);
  next->level_generation = level_generation;
  send(std::move(next), who, tracks);
}

void scene_publisher::send(std::shared_ptr<scene_snapshot> next, const participants& who,
                           const std::vector<sprite_track>& tracks) {
  mark_selections(*next, who.list());
  mark_avatars(*next, who.list());
  // Participants of other nodes (fleet mode) are drawn as those of this one.
  mark_selections(*next, who.guests(), false);
  mark_avatars(*next, who.guests(), false);
  for (std::size_t i = 0; i < tracks.size() && i < next->scene.sprites.size(); ++i) {
    const level::vec3& p = tracks[i].position;
    next->scene.sprites[i].position = {float(p[0]), float(p[1]), float(p[2])};
  }
  current_ = std::move(next);
  who.for_each_client([&](const participant&, session_client& c) { c.deliver_scene(current_); });
}

std::uint32_t buffer_id(const scene_snapshot& s, const std::string& id) {
  for (std::size_t i = 0; i < s.model_ids.size(); ++i)
    if (s.model_ids[i] == id) return std::uint32_t(i + 1);
  for (std::size_t i = 0; i < s.sprite_ids.size(); ++i)
    if (s.sprite_ids[i] == id) return level::sprite_id_bit | std::uint32_t(i + 1);
  for (std::size_t i = 0; i < s.light_ids.size(); ++i)
    if (s.light_ids[i] == id) return render::light_id_bit | std::uint32_t(i + 1);
  return 0;
}

// A participant's first selection is marked first (the one a single
// selection had before multi-selection).
void mark_selections(scene_snapshot& s, const std::vector<participant>& who, bool afresh) {
  if (afresh) s.selections.clear();
  for (const participant& p : who) {
    const level::rgb c = color_of(p);
    for (const std::string& object : selected(p))
      if (const std::uint32_t id = buffer_id(s, object))
        s.selections.push_back({p.id, render::outline_mark{id, c.r, c.g, c.b}});
  }
}

void mark_avatars(scene_snapshot& s, const std::vector<participant>& who, bool afresh) {
  if (afresh) s.avatars.clear();
  for (const participant& p : who) s.avatars.push_back({p.id, p.camera, color_of(p)});
}

}  // namespace roomcast::server
