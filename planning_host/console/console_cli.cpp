#include "planning_host/console/console_cli.hpp"

#include "planning_host/console/console_view.hpp"

namespace rig::planning {

void add_console_options(CLI::App& app, ConsoleCliOptions& o, std::string default_web_dir) {
  o.web_dir = std::move(default_web_dir);
  app.add_option("--console", o.address,
                 "serve the operator console on ADDR:PORT (e.g. 127.0.0.1:" + std::to_string(kDefaultConsolePort) +
                     "; 'default' for that, 'none' for no console); an address other than 127.0.0.1\n"
                     "needs --console-token-file")
      ->type_name("ADDR:PORT");
  app.add_option("--console-token-file", o.token_file,
                 "the console's token (first line, >= 16 characters): commands that change the plan need it")
      ->type_name("FILE");
  app.add_option("--console-web", o.web_dir, "the console page's folder (default: the source tree's)")->type_name("DIR");
}

std::optional<std::string> start_console(const ConsoleCliOptions& o, std::string welcome, ConsoleEndpoint& c) {
  ConsoleOptions co;
  if (o.address != "default") {
    auto a = parse_console_address(o.address);
    if (auto* e = std::get_if<std::string>(&a)) return "--console: " + *e;
    co.address = std::get<ConsoleAddress>(a);
  }
  if (!o.token_file.empty())
    if (auto err = read_token_file(o.token_file, co.token)) return "--console-token-file: " + *err;
  co.web_dir = o.web_dir;
  c.hub.set_welcome(std::move(welcome));
  return c.http.start(co);
}

void take_operator_commands(ConsoleHub& hub, const std::function<OperatorAnswer(const OperatorCommand&)>& operate) {
  for (const auto& p : hub.drain()) {
    const OperatorAnswer a = operate(p->command);
    hub.publish(answer_message(p->command, a.accepted, a.text));
    ConsoleHub::answer(*p, a.accepted, a.text);
  }
}

}  // namespace rig::planning
