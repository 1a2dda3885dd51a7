#pragma once

#include <glm/mat3x3.hpp>
#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>

#include "renderer/mesh.hpp"
#include "renderer/scene.hpp"

namespace roomcast::render {

inline constexpr double near_plane = 0.05;
inline constexpr double far_plane = 1000.0;

// The point of the mesh's own space that the model's position puts in place.
glm::dvec3 pivot_point(const mesh& m, pivot_mode mode);

// M = T(position) . Rz . Ry . Rx . S(scale) . T(-pivot), built in double.
glm::dmat4 model_matrix(const model_instance& model);

// The inverse transpose of M's upper 3x3: turns object normals into world normals.
glm::dmat3 normal_matrix(const glm::dmat4& model);

// (-sin(yaw)cos(pitch), sin(pitch), -cos(yaw)cos(pitch)), degrees in.
glm::dvec3 camera_forward(const camera& cam);

// lookAt(eye, eye + forward, +Y).
glm::dmat4 view_matrix(const camera& cam);

// OpenGL's perspective: vertical fov in degrees, near 0.05, far 1000.
glm::dmat4 projection_matrix(double fov_deg, double aspect);

// A camera's pitch clamped to [-89, 89].
camera clamped(camera cam);

}  // namespace roomcast::render
