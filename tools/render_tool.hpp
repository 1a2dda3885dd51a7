#pragma once

#include <iosfwd>
#include <string>
#include <vector>

namespace roomcast::tools {

// roomcast-render: renders a level or OBJ to an image and times it, printing
// the same one JSON line as `glref render`. Returns the exit status: 0, or 2
// after a message on `err` for bad arguments or files.
int run_render_tool(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);

}  // namespace roomcast::tools
