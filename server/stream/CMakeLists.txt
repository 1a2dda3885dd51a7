# One client's stream of frames (below the session, which links it): pacing,
# the send window, rate control, the format pick, the video encoder's state
# and the frame header. It knows nothing of sessions, sockets or HTTP, so the
# whole of it is tested without either.
add_library(roomcast_stream STATIC
  client_stream.cpp
  format_pick.cpp
  frame_formats.cpp
  frame_header.cpp
  rate_control.cpp
  render_load.cpp
  send_window.cpp
  video_stream.cpp
)
roomcast_include_root(roomcast_stream server/stream)
target_link_libraries(roomcast_stream PUBLIC roomcast_codecs PRIVATE Boost::headers Boost::json)
