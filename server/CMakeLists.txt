# The level model: the level document, its JSON form, validation, assets.
add_library(roomcast_level STATIC
  asset_store.cpp
  durable_file.cpp
  edit_ops.cpp
  level.cpp
  scene_builder.cpp
  session_store.cpp
)
target_include_directories(roomcast_level PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(roomcast_level PUBLIC roomcast_renderer Boost::json)

# The server: listener, HTTP, WebSocket sessions, the level sessions, the render pool.
find_package(spdlog REQUIRED)
add_library(roomcast_server STATIC
  api_handler.cpp
  asset_listing.cpp
  asset_upload.cpp
  avatar.cpp
  camera_rig.cpp
  client_session.cpp
  frame_header.cpp
  http_handler.cpp
  http_session.cpp
  level_session.cpp
  listener.cpp
  messages.cpp
  metrics.cpp
  origin.cpp
  picking.cpp
  protocol.cpp
  render_pool.cpp
  server.cpp
  sprite_motion.cpp
  static_files.cpp
  tokens.cpp
  websocket_session.cpp
)
target_link_libraries(roomcast_server PUBLIC roomcast_level roomcast_renderer Boost::headers Boost::json
  Threads::Threads spdlog::spdlog CLI11::CLI11)

add_executable(roomcast main.cpp)
target_link_libraries(roomcast PRIVATE roomcast_server CLI11::CLI11)
target_compile_definitions(roomcast PRIVATE
  ROOMCAST_DEFAULT_LEVELS="${PROJECT_SOURCE_DIR}/levels"
  ROOMCAST_DEFAULT_WEB="${PROJECT_SOURCE_DIR}/web")
# g++ 12 with -O2+ and -fsanitize reports Beast's basic_parser (boost::optional
# in content_length_unchecked) as maybe uninitialized: a false positive in Boost.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(http_session.cpp PROPERTIES COMPILE_OPTIONS "-Wno-maybe-uninitialized")
endif()
