# roomcast-render: a level or OBJ to PNG/JPEG, with timings; the renderer with no server.
add_library(roomcast_render_tool STATIC render_tool.cpp)
target_include_directories(roomcast_render_tool PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(roomcast_render_tool PUBLIC roomcast_level PRIVATE CLI11::CLI11)

add_executable(roomcast-render render_main.cpp)
target_link_libraries(roomcast-render PRIVATE roomcast_render_tool)
