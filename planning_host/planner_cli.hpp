// planner_cli: the planner's settings on a command line (`plan`, `serve` and `fleet-serve`
// share them).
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

// --auth-key-file FILE for the planning host's commands that open links (serve,
// fleet-serve): one key for every session, one planner epoch counter (PROTOCOL.md §11.4, §14).
inline void add_auth_key_option(CLI::App& app, std::string& path) {
  app.add_option("--auth-key-file", path,
                 "authenticate every link frame with this 16-byte key (mode 0600; every\n"
                 "control host needs the same key); the epoch counter is kept in\n"
                 "FILE.planner.epoch (link/PROTOCOL.md section 11). Off by default")
      ->type_name("FILE");
}

}  // namespace rig::planning
