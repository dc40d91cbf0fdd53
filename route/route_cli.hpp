// route_cli: the route domain's values on a command line (util/cli.hpp forms).
#pragma once

#include "route/route.hpp"
#include "util/cli.hpp"

namespace rig::route {

// X,Y,D: a state, e.g. 3,3,S.
inline cli::ValueForm<State> state_form() {
  return {"X,Y,D", "X,Y,D with D one of N,E,S,W", [](const std::string& t) { return parse_state(t); }};
}

// X,Y: a cell, both coordinates >= 0.
inline cli::ValueForm<Cell> cell_form() {
  return {"X,Y", "X,Y", [](const std::string& t) { return parse_cell(t); }};
}

}  // namespace rig::route
