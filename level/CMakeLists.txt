# The level model: the level document and its JSON form, validation, names and
# paths, the op table, edit ops and the edit history, the asset store, the
# durable session store, building the renderer's scene, picking (what a
# pixel of a frame shows, the editor's handles at a selection) and opening a
# level for a session. No sockets, no threads of its own.
add_library(roomcast_level STATIC
  asset_listing.cpp
  asset_store.cpp
  asset_thumbnail.cpp
  asset_upload.cpp
  edit_history.cpp
  edit_ops.cpp
  exact_json.cpp
  level.cpp
  level_files.cpp
  level_reader.cpp
  level_writer.cpp
  names.cpp
  op_table.cpp
  picking.cpp
  restore_ops.cpp
  scene_builder.cpp
  scene_update.cpp
  session_history.cpp
  session_level.cpp
  session_store.cpp
)
roomcast_include_root(roomcast_level level)
target_link_libraries(roomcast_level PUBLIC roomcast_renderer roomcast_common Boost::json)
