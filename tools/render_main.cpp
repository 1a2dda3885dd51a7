#include <iostream>

#include "tools/render_tool.hpp"

int main(int argc, char** argv) {
  return roomcast::tools::run_render_tool(std::vector<std::string>(argv + 1, argv + argc), std::cout,
                                          std::cerr);
}
