// libFuzzer entry point: every input goes through run_gltf (fuzz/drivers.hpp).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "fuzz/drivers.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  roomcast::fuzz::run_gltf(std::string_view(reinterpret_cast<const char*>(data), size));
  return 0;
}
