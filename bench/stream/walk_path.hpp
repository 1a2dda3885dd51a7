#pragma once

#include "renderer/scene.hpp"

namespace roomcast::bench {

// The scripted walk the encoder and remote benchmarks follow, frame by frame
// at `fps`: from `start`, three seconds forward at walking speed (1.4 m/s),
// then a turn to the left at 90 degrees a second, then still.
render::camera walk_camera(const render::camera& start, int frame, double fps);

}  // namespace roomcast::bench
