// The console's command-line options and its start-up, shared by `planning_host serve`
// (one robot) and `planning_host fleet-serve` (a fleet): --console, --console-token-file,
// --console-token-out, --console-web, and the loop's side of the inbox (answered on the
// planner's thread).
#pragma once

#include <functional>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>

#include "planning_host/console/console_hub.hpp"
#include "planning_host/console/console_server.hpp"
#include "planning_host/link_server.hpp"
#include "util/cli.hpp"

namespace rig::planning {

struct ConsoleCliOptions {
  std::string address;  // "" or "none": no console; "default": 127.0.0.1:kDefaultConsolePort
  std::string token_file;  // the operator's token; "": a new one for this run, written to token_out
  std::string token_out;   // "": console_token_beside() of the run's outputs
  std::string web_dir;     // the page's folder
  bool on() const { return !address.empty() && address != "none"; }
};

// --console, --console-token-file, --console-token-out, --console-web (default `default_web_dir`).
void add_console_options(CLI::App& app, ConsoleCliOptions& o, std::string default_web_dir);

// Where a made token goes by default: console.token in the folder of the first non-empty
// path of `outputs` (the run's --trace-json, --journal, ...), else in the current folder.
std::string console_token_beside(std::initializer_list<std::string_view> outputs);

// The console beside the link loop: its server runs on CivetWeb's threads; the planner's
// thread only drains the inbox at its safe point and publishes (never waits on a client).
struct ConsoleEndpoint {
  ConsoleHub hub;
  ConsoleServer http{hub};
  std::string token_file;  // where the token is (given, or made and written at start)
};
// Binds the console with `welcome` as every client's first message: with the token of
// --console-token-file, else with a new random one written (mode 0600) to
// `o.token_out`, or `default_token_out` when that is empty. An error naming the option
// otherwise.
std::optional<std::string> start_console(const ConsoleCliOptions& o, std::string welcome, ConsoleEndpoint& c,
                                         const std::string& default_token_out);

// On the planner's thread: answers each waiting command with `operate`, publishes the
// answer to every client and hands it to the waiting server thread.
void take_operator_commands(ConsoleHub& hub, const std::function<OperatorAnswer(const OperatorCommand&)>& operate);

}  // namespace rig::planning
