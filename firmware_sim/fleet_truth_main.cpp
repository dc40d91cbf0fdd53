// fleet_truth: reads the truth logs of a fleet run (robot --robot ... --truth-log F writes
// one per robot, fleet.hpp) and reports the closest approach of any two bodies over the
// run, and whether two were ever closer than one body length. Exit 0 when never, 1 when
// they were, 2 on a bad log or usage (named on stderr).
#include <cstdio>
#include <string>
#include <vector>

#include "firmware_sim/fleet.hpp"
#include "util/cli.hpp"

int main(int argc, char** argv) {
  std::vector<std::string> paths;
  double limit_m = rig::sim::kBodySide_m;
  CLI::App app{"", "fleet_truth"};
  rig::cli::configure(app,
                      "usage: fleet_truth LOG LOG [LOG...] [--limit-m D]\n"
                      "  The closest approach of any two bodies over their truth logs (ticks at\n"
                      "  equal sim times), and whether any two came closer than one body length.\n"
                      "  Exit 0: never; 1: they did; 2: a bad log.\n",
                      "");
  app.add_option("logs", paths, "truth logs, one per robot")->required()->expected(2, 15)->type_name("LOG");
  app.add_option("--limit-m", limit_m, "the distance never to come under [m] (default one body, 0.30)")
      ->type_name("D");
  if (const auto status = rig::cli::parse(app, argc, argv, 2)) return *status;
  std::vector<std::vector<rig::sim::TruthEntry>> logs;
  for (const auto& p : paths) {
    std::string error;
    auto log = rig::sim::read_truth_log(p, &error);
    if (!log) {
      std::fprintf(stderr, "fleet_truth: %s\n", error.c_str());
      return 2;
    }
    logs.push_back(std::move(*log));
  }
  const auto near = rig::sim::closest_approach(logs);
  if (near.common_ticks == 0) {
    std::fprintf(stderr, "fleet_truth: the logs share no tick time (not from one fleet run?)\n");
    return 2;
  }
  const bool too_close = near.distance_m < limit_m;
  std::printf("closest approach %.3f m at t=%.3f s between %s and %s (%zu common ticks); %s %.2f m\n",
              near.distance_m, near.t_s, paths[near.a].c_str(), paths[near.b].c_str(), near.common_ticks,
              too_close ? "CLOSER than" : "never closer than", limit_m);
  return too_close ? 1 : 0;
}
