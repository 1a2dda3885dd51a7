# The level model: the level document, its JSON form, validation, assets.
add_library(roomcast_level STATIC
  asset_store.cpp
  level.cpp
  scene_builder.cpp
)
target_include_directories(roomcast_level PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(roomcast_level PUBLIC roomcast_renderer Boost::json)
