#pragma once

// The random valid edits an editor of roomcast-soak sends: models, lights and
// sprites of its own, the sun, the ambient light, undo and redo.

#include <array>
#include <random>
#include <string>
#include <vector>

#include <boost/json.hpp>

#include "bench/soak/soak_level.hpp"

namespace roomcast::bench::soak {

class edit_chooser {
 public:
  // Draws from `rng`, the editor's, which outlives this.
  explicit edit_chooser(std::mt19937& rng) : rng_(rng) {}

  void set_level(const level_box& box, const level_assets& assets) {
    box_ = box;
    assets_ = assets;
  }

  // A random valid edit (without "type" and "seq"). Updates and removes name only
  // this editor's own objects, so that they never meet another editor's remove;
  // the sun and the ambient light are everyone's, so an undo of them may be refused
  // (conflict). `ids_ok` is false while an undo or redo is on its way: what it will
  // add or remove is unknown, so then only edits that name no id go out.
  boost::json::object choose(bool ids_ok);

  // The ids of this editor's own models, lights and sprites follow its applied
  // ops (an add, or an undo or redo that adds or removes); a remove takes the id
  // out as it is sent, so that nothing else is sent for it.
  void track_own(const boost::json::object& op);

 private:
  // The kinds of edit, in the order of weights().
  enum kind {
    add_model,
    update_model,
    remove_model,
    add_light,
    update_light,
    remove_light,
    add_sprite,
    update_sprite,
    remove_sprite,
    set_sun,
    set_ambient,
    undo,
    redo,
    kinds
  };
  std::array<double, kinds> weights(bool ids_ok) const;
  boost::json::object model_edit(int which);
  boost::json::object light_edit(int which);
  boost::json::object sprite_edit(int which);
  boost::json::object shared_edit(int which);
  // Takes a random own id out of `own` (for a remove) or just picks one.
  std::string pick(std::vector<std::string>& own, bool take);
  boost::json::array random_position(double y_lo, double y_hi);
  std::string random_colour();

  std::mt19937& rng_;
  level_box box_;
  level_assets assets_;
  std::vector<std::string> models_, lights_, sprites_;
};

}  // namespace roomcast::bench::soak
