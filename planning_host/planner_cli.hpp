// planner_cli: the planner's settings on a command line (`plan` and `serve` share them).
#pragma once

#include <string>

#include "planning_host/planner.hpp"
#include "planning_host/route_domain.hpp"
#include "util/cli.hpp"

namespace rig::planning {

// full|stream: PlanMode.
inline cli::ValueForm<PlanMode> plan_mode_form() {
  return {"full|stream", "full or stream", [](const std::string& t) -> std::optional<PlanMode> {
            if (t == "full") return PlanMode::Full;
            if (t == "stream") return PlanMode::Stream;
            return std::nullopt;
          }};
}

// An evaluation criterion's name (route_domain.hpp), checked.
inline cli::ValueForm<std::string> criterion_form() {
  return {"NAME", "manhattan, euclidean or fewest-turns", [](const std::string& t) -> std::optional<std::string> {
            if (!criterion_by_name(t)) return std::nullopt;
            return t;
          }};
}

}  // namespace rig::planning
