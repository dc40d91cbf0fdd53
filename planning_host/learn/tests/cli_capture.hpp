// The learn CLI run in process with its stdout and stderr captured (the learn tests).
#pragma once

#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "planning_host/learn/learn_cli.hpp"

namespace rig::learn {

struct Captured {
  int code;
  std::string out, err;
};

inline Captured cli(std::vector<std::string> args) {
  args.insert(args.begin(), "learn");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  std::ostringstream out, err;
  auto* old_out = std::cout.rdbuf(out.rdbuf());
  auto* old_err = std::cerr.rdbuf(err.rdbuf());
  const int code = learn_main(static_cast<int>(argv.size()), argv.data());
  std::cout.rdbuf(old_out);
  std::cerr.rdbuf(old_err);
  return {code, out.str(), err.str()};
}

}  // namespace rig::learn
