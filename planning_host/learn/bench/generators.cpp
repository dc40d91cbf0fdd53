#include "planning_host/learn/bench/generators.hpp"

#include <algorithm>
#include <random>
#include <stdexcept>

namespace rig::learn::bench {

namespace {

using pddl::Atom;
using pddl::Problem;
using Rng = std::mt19937;

std::string nth(const std::string& stem, int i) { return stem + std::to_string(i); }
int pick(Rng& rng, int n) { return std::uniform_int_distribution<int>(0, n - 1)(rng); }
int other(Rng& rng, int n, int not_this) {  // n >= 2
  const int k = pick(rng, n - 1);
  return k >= not_this ? k + 1 : k;
}
void goal(Problem& p, const std::string& pred, std::vector<std::string> args) {
  p.goal.push_back({true, {pred, std::move(args)}});
}

Problem blocksworld(int size, Rng& rng) {
  const int n = 2 + size;
  Problem p{"bw-gen", "blocksworld", {}, {}, {}};
  for (int i = 0; i < n; ++i) p.objects.push_back({nth("b", i), "block"});
  auto stacks = [&](std::vector<Atom>& out) {
    std::vector<int> order(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) order[static_cast<std::size_t>(i)] = i;
    std::shuffle(order.begin(), order.end(), rng);
    std::vector<char> covered(static_cast<std::size_t>(n), 0);
    for (std::size_t i = 0; i < order.size(); ++i) {
      if (i > 0 && pick(rng, 3) != 0) {
        out.push_back({"on", {nth("b", order[i]), nth("b", order[i - 1])}});
        covered[static_cast<std::size_t>(order[i - 1])] = 1;
      } else {
        out.push_back({"ontable", {nth("b", order[i])}});
      }
    }
    for (int i = 0; i < n; ++i)
      if (!covered[static_cast<std::size_t>(i)]) out.push_back({"clear", {nth("b", i)}});
  };
  stacks(p.init);
  p.init.push_back({"handempty", {}});
  for (int tries = 0; tries < 20 && p.goal.empty(); ++tries) {
    std::vector<Atom> target;
    stacks(target);
    for (const auto& a : target)
      if (a.pred == "on" && std::find(p.init.begin(), p.init.end(), a) == p.init.end() && p.goal.size() < 3)
        p.goal.push_back({true, a});
  }
  if (p.goal.empty()) goal(p, "holding", {"b0"});
  return p;
}

Problem gripper(int size, Rng& rng) {
  const int rooms = size >= 3 ? 3 : 2, balls = 1 + size;
  Problem p{"gripper-gen", "gripper", {}, {}, {}};
  for (int r = 0; r < rooms; ++r) p.objects.push_back({nth("room", r), "room"});
  p.objects.push_back({"left", "gripper"});
  p.objects.push_back({"right", "gripper"});
  p.init = {{"at-robby", {nth("room", pick(rng, rooms))}}, {"free", {"left"}}, {"free", {"right"}}};
  for (int b = 0; b < balls; ++b) {
    p.objects.push_back({nth("ball", b), "ball"});
    const int at = pick(rng, rooms);
    p.init.push_back({"at", {nth("ball", b), nth("room", at)}});
    goal(p, "at", {nth("ball", b), nth("room", other(rng, rooms, at))});
  }
  return p;
}

Problem ferry(int size, Rng& rng) {
  const int locs = size >= 2 ? 3 : 2, cars = 1 + size;
  Problem p{"ferry-gen", "ferry", {}, {}, {}};
  for (int l = 0; l < locs; ++l) p.objects.push_back({nth("l", l), "location"});
  p.init = {{"at-ferry", {nth("l", pick(rng, locs))}}, {"empty-ferry", {}}};
  for (int c = 0; c < cars; ++c) {
    p.objects.push_back({nth("c", c), "car"});
    const int at = pick(rng, locs);
    p.init.push_back({"at", {nth("c", c), nth("l", at)}});
    goal(p, "at", {nth("c", c), nth("l", other(rng, locs, at))});
  }
  return p;
}

Problem miconic(int size, Rng& rng) {
  const int floors = 1 + size, people = size;
  Problem p{"miconic-gen", "miconic", {}, {}, {}};
  for (int f = 0; f < floors; ++f) p.objects.push_back({nth("f", f), "floor"});
  for (int i = 0; i < floors; ++i)
    for (int j = i + 1; j < floors; ++j) p.init.push_back({"above", {nth("f", i), nth("f", j)}});
  p.init.push_back({"lift-at", {nth("f", pick(rng, floors))}});
  for (int i = 0; i < people; ++i) {
    p.objects.push_back({nth("p", i), "passenger"});
    const int from = pick(rng, floors);
    p.init.push_back({"origin", {nth("p", i), nth("f", from)}});
    p.init.push_back({"destin", {nth("p", i), nth("f", other(rng, floors, from))}});
    goal(p, "served", {nth("p", i)});
  }
  return p;
}

Problem logistics(int size, Rng& rng) {
  Problem p{"logistics-gen", "logistics", {}, {}, {}};
  const std::vector<std::string> locs = {"ap0", "po0", "ap1", "po1"};
  p.objects = {{"c0", "city"}, {"c1", "city"}, {"ap0", "airport"}, {"ap1", "airport"},
               {"po0", "location"}, {"po1", "location"}, {"t0", "truck"}, {"t1", "truck"}, {"pl", "airplane"}};
  p.init = {{"in-city", {"ap0", "c0"}}, {"in-city", {"po0", "c0"}}, {"in-city", {"ap1", "c1"}},
            {"in-city", {"po1", "c1"}}, {"at", {"t0", pick(rng, 2) ? "ap0" : "po0"}},
            {"at", {"t1", pick(rng, 2) ? "ap1" : "po1"}}, {"at", {"pl", pick(rng, 2) ? "ap0" : "ap1"}}};
  for (int i = 0; i < size; ++i) {
    p.objects.push_back({nth("pk", i), "package"});
    const int at = pick(rng, 4);
    p.init.push_back({"at", {nth("pk", i), locs[static_cast<std::size_t>(at)]}});
    goal(p, "at", {nth("pk", i), locs[static_cast<std::size_t>(other(rng, 4, at))]});
  }
  return p;
}

Problem visitall(int size, Rng& rng) {
  const int w = 2, h = 1 + size;
  Problem p{"visitall-gen", "visitall", {}, {}, {}};
  auto cell = [](int x, int y) { return "x" + std::to_string(x) + "y" + std::to_string(y); };
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      p.objects.push_back({cell(x, y), "place"});
      goal(p, "visited", {cell(x, y)});
      if (x + 1 < w) {
        p.init.push_back({"connected", {cell(x, y), cell(x + 1, y)}});
        p.init.push_back({"connected", {cell(x + 1, y), cell(x, y)}});
      }
      if (y + 1 < h) {
        p.init.push_back({"connected", {cell(x, y), cell(x, y + 1)}});
        p.init.push_back({"connected", {cell(x, y + 1), cell(x, y)}});
      }
    }
  const std::string start = cell(pick(rng, w), pick(rng, h));
  p.init.push_back({"at-robot", {start}});
  p.init.push_back({"visited", {start}});
  return p;
}

Problem hanoi(int size, Rng& rng) {
  const int discs = std::min(4, 1 + size);
  Problem p{"hanoi-gen", "hanoi", {}, {}, {}};
  for (int g = 1; g <= 3; ++g) p.objects.push_back({nth("peg", g), "peg"});
  for (int d = 1; d <= discs; ++d) p.objects.push_back({nth("d", d), "disc"});
  for (int d = 1; d <= discs; ++d) {  // d1 is the smallest
    for (int g = 1; g <= 3; ++g) p.init.push_back({"smaller", {nth("peg", g), nth("d", d)}});
    for (int e = d + 1; e <= discs; ++e) p.init.push_back({"smaller", {nth("d", e), nth("d", d)}});
  }
  const int from = 1 + pick(rng, 3), to = 1 + other(rng, 3, from - 1);
  for (int g = 1; g <= 3; ++g)
    if (g != from) p.init.push_back({"clear", {nth("peg", g)}});
  std::string below = nth("peg", from), goal_below = nth("peg", to);
  for (int d = discs; d >= 1; --d) {
    p.init.push_back({"on", {nth("d", d), below}});
    goal(p, "on", {nth("d", d), goal_below});
    below = goal_below = nth("d", d);
  }
  p.init.push_back({"clear", {"d1"}});
  return p;
}

Problem childsnack(int size, Rng& rng) {
  const int children = 1 + size, tables = size >= 2 ? 2 : 1;
  Problem p{"childsnack-gen", "childsnack", {}, {}, {}};
  for (int t = 0; t < tables; ++t) p.objects.push_back({nth("table", t), "place"});
  p.objects.push_back({"tray0", "tray"});
  p.init.push_back({"at", {"tray0", "kitchen"}});
  int allergic = 0;
  for (int c = 0; c < children; ++c) {
    p.objects.push_back({nth("ch", c), "child"});
    p.objects.push_back({nth("br", c), "bread-portion"});
    p.objects.push_back({nth("co", c), "content-portion"});
    p.objects.push_back({nth("s", c), "sandwich"});
    p.init.push_back({"at-kitchen-bread", {nth("br", c)}});
    p.init.push_back({"at-kitchen-content", {nth("co", c)}});
    p.init.push_back({"waiting", {nth("ch", c), nth("table", pick(rng, tables))}});
    if (pick(rng, 2) == 0) {
      p.init.push_back({"allergic-gluten", {nth("ch", c)}});
      ++allergic;
    }
    goal(p, "served", {nth("ch", c)});
  }
  for (int i = 0; i < allergic; ++i) {  // enough gluten-free portions for the allergic
    p.init.push_back({"no-gluten-bread", {nth("br", i)}});
    p.init.push_back({"no-gluten-content", {nth("co", children - 1 - i)}});
  }
  return p;
}

Problem sokoban(int size, Rng& rng) {
  const int n = 4 + size;
  Problem p{"sokoban-gen", "sokoban", {}, {}, {}};
  for (int i = 0; i < n; ++i) p.objects.push_back({nth("c", i), "cell"});
  p.objects.push_back({"right", "dir"});
  p.objects.push_back({"left", "dir"});
  for (int i = 0; i + 1 < n; ++i) {
    p.init.push_back({"adj", {nth("c", i), nth("c", i + 1), "right"}});
    p.init.push_back({"adj", {nth("c", i + 1), nth("c", i), "left"}});
  }
  const int box = 1 + pick(rng, n - 2);  // never at an end
  const bool from_left = pick(rng, 2) == 0;
  const int robot = from_left ? pick(rng, box) : box + 1 + pick(rng, n - 1 - box);
  const int target = from_left ? box + 1 + pick(rng, n - 1 - box) : pick(rng, box);
  p.init.push_back({"at-robot", {nth("c", robot)}});
  p.init.push_back({"at-box", {nth("c", box)}});
  goal(p, "at-box", {nth("c", target)});
  return p;
}

}  // namespace

const std::vector<std::string>& bench_domains() {
  static const std::vector<std::string> kDomains = {"blocksworld", "gripper", "ferry",      "miconic", "logistics",
                                                    "visitall",    "hanoi",   "childsnack", "sokoban"};
  return kDomains;
}

pddl::Problem generate(const std::string& domain, int size, unsigned seed) {
  Rng rng(seed);
  Problem p;
  if (domain == "blocksworld") p = blocksworld(size, rng);
  else if (domain == "gripper") p = gripper(size, rng);
  else if (domain == "ferry") p = ferry(size, rng);
  else if (domain == "miconic") p = miconic(size, rng);
  else if (domain == "logistics") p = logistics(size, rng);
  else if (domain == "visitall") p = visitall(size, rng);
  else if (domain == "hanoi") p = hanoi(size, rng);
  else if (domain == "childsnack") p = childsnack(size, rng);
  else if (domain == "sokoban") p = sokoban(size, rng);
  else throw std::invalid_argument("no generator for domain '" + domain + "'");
  p.name = domain + "-s" + std::to_string(size) + "-seed" + std::to_string(seed);
  return p;
}

}  // namespace rig::learn::bench
