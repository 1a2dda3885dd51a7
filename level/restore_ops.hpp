#pragma once

#include <boost/json/array.hpp>

#include "level/level.hpp"

namespace roomcast::level {

// The ops that turn `current` into `target`, for a batch applied as trusted
// (docs/protocol.md "History"): removes of the objects `target` lacks (or
// holds in another order), updates of the ones it holds otherwise (every
// field, a missing optional one at its default), adds of the ones `current`
// lacks under their own id and at their own place, then set_sun and
// set_level where those differ. Applied to `current` in this order the batch
// gives `target` exactly; empty when the two are the same.
boost::json::array restore_ops(const level_doc& current, const level_doc& target);

}  // namespace roomcast::level
