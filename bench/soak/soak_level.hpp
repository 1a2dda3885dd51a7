#pragma once

// What roomcast-soak's clients take from the level of the first welcome: where
// walkers keep to and editors put things, and the assets there are to add.

#include <string>
#include <vector>

#include <boost/json.hpp>

namespace roomcast::bench::soak {

// The part of the level the walkers keep to and the editors put things in: the box
// of the level's lights, spawn and models other than the shell, less a margin.
struct level_box {
  double x0 = -5, x1 = 5, z0 = -5, z1 = 5;
  double cx() const { return (x0 + x1) / 2; }
  double cz() const { return (z0 + z1) / 2; }
  bool contains(double x, double z) const { return x >= x0 && x <= x1 && z >= z0 && z <= z1; }
};

level_box box_of(const boost::json::object& scene);

// The assets the level already uses, which are there to add more of.
struct level_assets {
  std::vector<std::string> models;    // OBJ paths of models that are not the shell
  std::vector<std::string> textures;  // sprite textures
};

level_assets assets_of(const boost::json::object& scene);

}  // namespace roomcast::bench::soak
