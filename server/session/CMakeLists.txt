# A running session: participants, cameras, edits applied in order, the
# journal, scene publication, the render pool and frames. No HTTP.
add_library(roomcast_session STATIC
  camera_rig.cpp
  client_session.cpp
  edit_locks.cpp
  fleet_link.cpp
  fleet_op_log.cpp
  held_messages.cpp
  journal_flusher.cpp
  journal_op_log.cpp
  level_session.cpp
  level_session_edits.cpp
  level_session_files.cpp
  level_session_fleet.cpp
  level_session_history.cpp
  message_rate_limit.cpp
  messages.cpp
  metrics.cpp
  participants.cpp
  protocol.cpp
  render_pool.cpp
  scene_publisher.cpp
  session_persistence.cpp
  sprite_motion.cpp
  thumbnails.cpp
  tokens.cpp
)
roomcast_include_root(roomcast_session server/session)
target_link_libraries(roomcast_session
  PUBLIC roomcast_level roomcast_stream roomcast_codecs roomcast_collision roomcast_fleet Boost::headers Boost::json Threads::Threads
  PRIVATE spdlog::spdlog)
