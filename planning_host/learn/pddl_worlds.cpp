#include "planning_host/learn/pddl_worlds.hpp"

#include <algorithm>
#include <random>
#include <set>
#include <stdexcept>

#include "strips/strips.hpp"

namespace rig::learn {

namespace {

using pddl::Atom;
using pddl::Problem;

std::string nth(const std::string& stem, int i) { return stem + std::to_string(i); }

// n blocks in random stacks (each block, in a shuffled order, on the one before it with
// probability 2/3, else on the table): the on/ontable/clear atoms of that arrangement.
std::vector<Atom> random_stacks(int n, std::mt19937& rng, bool with_hand) {
  std::vector<int> order(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) order[static_cast<std::size_t>(i)] = i;
  std::shuffle(order.begin(), order.end(), rng);
  std::vector<Atom> out;
  std::uniform_int_distribution<int> coin(0, 2);
  for (std::size_t i = 0; i < order.size(); ++i) {
    const std::string b = nth("b", order[i]);
    const bool on_previous = i > 0 && coin(rng) != 0;
    if (on_previous) out.push_back({"on", {b, nth("b", order[i - 1])}});
    else out.push_back({"ontable", {b}});
  }
  // Clear: the blocks nothing is on.
  for (int i = 0; i < n; ++i) {
    const std::string b = nth("b", i);
    const bool covered = std::any_of(out.begin(), out.end(), [&](const Atom& a) { return a.pred == "on" && a.args[1] == b; });
    if (!covered) out.push_back({"clear", {b}});
  }
  if (with_hand) out.push_back({"handempty", {}});
  return out;
}

Problem blocks(int objects, std::mt19937& rng) {
  const int n = std::max(2, objects);
  Problem p{"blocks-" + std::to_string(n), "blocks", {}, {}, {}};
  for (int i = 0; i < n; ++i) p.objects.push_back({nth("b", i), "block"});
  p.init = random_stacks(n, rng, true);
  for (int tries = 0; tries < 20 && p.goal.empty(); ++tries) {
    for (const auto& a : random_stacks(n, rng, false))
      if (a.pred == "on" && std::find(p.init.begin(), p.init.end(), a) == p.init.end())
        p.goal.push_back({true, a});
  }
  if (p.goal.empty()) p.goal.push_back({true, {"holding", {"b0"}}});
  if (p.goal.size() > 3) p.goal.resize(3);  // a few towers' worth, so plans stay short
  return p;
}

Problem gripper(int objects, std::mt19937& rng) {
  const int balls = std::max(1, objects - 4);
  Problem p{"gripper-" + std::to_string(balls), "gripper", {}, {}, {}};
  p.objects = {{"rooma", "room"}, {"roomb", "room"}, {"left", "gripper"}, {"right", "gripper"}};
  std::bernoulli_distribution coin(0.5);
  p.init = {{"at-robby", {coin(rng) ? "rooma" : "roomb"}}, {"free", {"left"}}, {"free", {"right"}}};
  for (int i = 0; i < balls; ++i) {
    const std::string b = nth("ball", i);
    p.objects.push_back({b, "ball"});
    const bool in_a = coin(rng);
    p.init.push_back({"at", {b, in_a ? "rooma" : "roomb"}});
    if (i < 4) p.goal.push_back({true, {"at", {b, in_a ? "roomb" : "rooma"}}});
  }
  return p;
}

Problem keys(int objects, std::mt19937& rng) {
  const int rooms = std::max(2, (objects + 2) / 3);
  Problem p{"keys-" + std::to_string(rooms), "keys", {}, {}, {}};
  for (int i = 0; i < rooms; ++i) p.objects.push_back({nth("r", i), "room"});
  for (int i = 0; i + 1 < rooms; ++i) p.objects.push_back({nth("d", i), "door"});
  for (int i = 0; i + 1 < rooms; ++i) p.objects.push_back({nth("k", i), "key"});
  p.init.push_back({"robot-at", {"r0"}});
  for (int i = 0; i + 1 < rooms; ++i) {
    const std::string d = nth("d", i), k = nth("k", i);
    std::uniform_int_distribution<int> where(0, i);
    p.init.push_back({"key-at", {k, nth("r", where(rng))}});
    p.init.push_back({"opens", {k, d}});
    p.init.push_back({"connects", {d, nth("r", i), nth("r", i + 1)}});
    p.init.push_back({"connects", {d, nth("r", i + 1), nth("r", i)}});
    p.init.push_back({"locked", {d}});
  }
  p.goal.push_back({true, {"robot-at", {nth("r", rooms - 1)}}});
  return p;
}

Problem workshop(int objects, std::mt19937& rng) {
  const int machines = std::max(2, objects / 3);
  const int parts = std::max(1, objects - machines);
  Problem p{"workshop-" + std::to_string(objects), "workshop", {}, {}, {}};
  for (int i = 0; i < machines; ++i) p.objects.push_back({nth("m", i), "machine"});
  std::uniform_int_distribution<int> machine(0, machines - 1);
  for (int i = 0; i < parts; ++i) {
    const std::string part = nth("p", i);
    p.objects.push_back({part, "part"});
    const int at = machine(rng);
    p.init.push_back({"at", {part, nth("m", at)}});
    if (i < 3) p.goal.push_back({true, {"done", {part}}});
    if (i == 0) p.goal.push_back({true, {"at", {part, nth("m", (at + 1) % machines)}}});
  }
  if (machine(rng) == 0) p.init.push_back({"powered", {"m0"}});
  return p;
}

}  // namespace

ApplicabilityCheck compare_applicability(const pddl::Domain& truth, const pddl::Domain& learned,
                                         const pddl::Problem& problem, int max_states) {
  const strips::Task task(truth.without_preconditions(), problem);
  const strips::Model true_model = task.model_of(truth);
  const strips::Model learned_model = task.model_of(learned);
  std::vector<strips::State> frontier{task.make_state(problem.init)};
  std::set<decltype(strips::State::bits)> seen{frontier[0].bits};
  ApplicabilityCheck out;
  for (std::size_t i = 0; i < frontier.size() && out.states < max_states; ++i, ++out.states) {
    const strips::State s = frontier[i];
    for (int g = 0; g < static_cast<int>(task.actions().size()); ++g) {
      const bool truly = strips::satisfied(true_model[static_cast<std::size_t>(g)], s);
      if (truly != strips::satisfied(learned_model[static_cast<std::size_t>(g)], s)) {
        out.mismatch = task.action_name(g) + (truly ? " applies" : " does not apply") + " in the true world but " +
                       (truly ? "not" : "does") + " under the learned domain in " + task.to_string(s);
        return out;
      }
      if (truly && seen.insert(task.apply(s, g).bits).second) frontier.push_back(task.apply(s, g));
    }
  }
  return out;
}

const std::vector<std::string>& pddl_families() {
  static const std::vector<std::string> kFamilies = {"blocks", "gripper", "keys", "workshop"};
  return kFamilies;
}

pddl::Problem make_pddl_problem(const std::string& family, int objects, unsigned seed) {
  std::mt19937 rng(seed);
  if (family == "blocks") return blocks(objects, rng);
  if (family == "gripper") return gripper(objects, rng);
  if (family == "keys") return keys(objects, rng);
  if (family == "workshop") return workshop(objects, rng);
  throw std::invalid_argument("unknown problem family '" + family + "'");
}

}  // namespace rig::learn
