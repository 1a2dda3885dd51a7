#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "level/level.hpp"
#include "renderer/scene.hpp"
#include "server/session/participants.hpp"
#include "server/session/scene_snapshot.hpp"
#include "server/session/sprite_motion.hpp"

namespace roomcast::server {

// The scene a session's frames render, and the one way a change reaches
// them: every publication is a new immutable snapshot, one version on, with
// everyone's selection and avatar and the sprites where their tracks are,
// handed to every live client. A new scene also updates the session's
// collision world before anyone hears of it. Used on the session's strand only.
class scene_publisher {
 public:
  // Version 1 of `scene`, whose objects are `level`'s; not sent (nobody has
  // joined yet).
  scene_publisher(render::scene scene, const level::level_doc& level);

  const std::shared_ptr<const scene_snapshot>& current() const { return current_; }
  // Why a walker cannot stand at the current level's spawn, or none.
  std::optional<std::string> spawn_warning() const;

  // The same scene, with what moved (cameras, selections, sprites).
  void publish(const participants& who, const std::vector<sprite_track>& tracks);
  // A new scene (an edit, a new level), whose objects are `level`'s.
  // `level_generation` counts the levels loaded into the session.
  void publish(render::scene scene, const level::level_doc& level, std::uint64_t level_generation,
               const participants& who, const std::vector<sprite_track>& tracks);

 private:
  void send(std::shared_ptr<scene_snapshot> next, const participants& who,
            const std::vector<sprite_track>& tracks);

  std::shared_ptr<const scene_snapshot> current_;
  // One per session; each new scene syncs it (only the models that changed).
  std::shared_ptr<collision::world> collision_ = std::make_shared<collision::world>();
};

// The selections as frames outline them: each participant's selected model
// or sprite, in the participant's colour (lights are not drawn).
// The id in the frame's id buffer of the model, sprite or light `id` (a
// light's is its marker's, which editors' frames with handles show); 0 for
// an unknown id.
std::uint32_t buffer_id(const scene_snapshot& s, const std::string& id);

void mark_selections(scene_snapshot& s, const std::vector<participant>& who, bool afresh = true);
// Every participant's camera, to draw as an avatar in the others' frames.
void mark_avatars(scene_snapshot& s, const std::vector<participant>& who, bool afresh = true);

}  // namespace roomcast::server
