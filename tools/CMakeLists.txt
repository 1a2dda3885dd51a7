# roomcast-render: a level or OBJ to PNG/JPEG, with timings; the renderer with no server.
add_executable(roomcast-render render_main.cpp render_tool.cpp)
target_link_libraries(roomcast-render PRIVATE roomcast_level CLI11::CLI11)
