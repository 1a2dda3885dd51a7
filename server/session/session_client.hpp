#pragma once

#include <memory>
#include <string>

#include "server/session/protocol.hpp"
#include "server/session/scene_snapshot.hpp"

namespace roomcast::server {

// What a level_session sees of a participant. Called on the session's strand
// (deliver_text also on its journal's flusher thread, held_messages.hpp);
// an implementation posts the work onto its own strand.
class session_client {
 public:
  virtual ~session_client() = default;
  // A text message for the client. A `replaceable` one (presence) may be
  // dropped when a newer replaceable one is queued behind it unsent.
  virtual void deliver_text(std::shared_ptr<const std::string> text, bool replaceable) = 0;
  // The scene changed: render from this snapshot from now on.
  virtual void deliver_scene(std::shared_ptr<const scene_snapshot> scene) = 0;
  // Ends the connection once the queued text messages are out (the server is
  // stopping, or the client's link was regenerated).
  virtual void disconnect(end_code code) = 0;
};

}  // namespace roomcast::server
