# libFuzzer targets, one per parser of untrusted input (docs/fuzzing.md).
# Built only with ROOMCAST_FUZZ, which instruments the whole build.

# tinyobjloader compiled from its header, so that the fuzzer sees its branches
# and ASan its memory accesses; Debian's shared library is neither. It is the
# same version as that library (one Debian package holds both), and symbols in
# the executable take precedence over the shared library's (an object
# library, so its objects are always linked in, whatever the order).
add_library(roomcast_fuzz_tinyobj OBJECT tinyobj_implementation.cpp)
target_link_libraries(roomcast_fuzz_tinyobj PUBLIC tinyobjloader::tinyobjloader)
# Third-party code: its warnings are not ours to fix.
target_compile_options(roomcast_fuzz_tinyobj PRIVATE -w)

# tinygltf the same way, for the glTF target: the header and the shared
# library come from one Debian package. Its JSON parser is nlohmann's
# (nlohmann-json3-dev, FUZZ_PACKAGES in scripts/lib.sh); images go through
# the renderer's decoders, so stb_image is not compiled in.
add_library(roomcast_fuzz_tinygltf OBJECT tinygltf_implementation.cpp)
target_link_libraries(roomcast_fuzz_tinygltf PUBLIC TinyGLTF::TinyGLTF)
target_compile_options(roomcast_fuzz_tinygltf PRIVATE -w)

# What each input goes through; the regression tests (tests/fuzz) share it.
add_library(roomcast_fuzz_drivers STATIC drivers.cpp)
roomcast_include_root(roomcast_fuzz_drivers fuzz)
target_link_libraries(roomcast_fuzz_drivers PUBLIC roomcast_session roomcast_level roomcast_renderer roomcast_codecs)

function(roomcast_fuzz_target name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE roomcast_fuzz_drivers ${ARGN})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

roomcast_fuzz_target(protocol_fuzz roomcast_fuzz_tinyobj)
roomcast_fuzz_target(level_fuzz)
roomcast_fuzz_target(obj_fuzz roomcast_fuzz_tinyobj)
roomcast_fuzz_target(gltf_fuzz roomcast_fuzz_tinyobj roomcast_fuzz_tinygltf)
