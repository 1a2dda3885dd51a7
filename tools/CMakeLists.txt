# roomcast-render: a level or OBJ to PNG/JPEG, with timings; the renderer with no server.
add_library(roomcast_render_tool STATIC render_tool.cpp)
roomcast_include_root(roomcast_render_tool tools)
target_link_libraries(roomcast_render_tool PUBLIC roomcast_level PRIVATE roomcast_codecs CLI11::CLI11 TBB::tbb)

add_executable(roomcast-render render_main.cpp)
target_link_libraries(roomcast-render PRIVATE roomcast_render_tool)
