#include "planning_host/console/console_cli.hpp"

#include "planning_host/console/console_view.hpp"

namespace rig::planning {

void add_console_options(CLI::App& app, ConsoleCliOptions& o, std::string default_web_dir) {
  o.web_dir = std::move(default_web_dir);
  app.add_option("--console", o.address,
                 "serve the operator console on ADDR:PORT (e.g. 127.0.0.1:" + std::to_string(kDefaultConsolePort) +
                     "; 'default' for that, 'none' for no console); every request\n"
                     "but the page's files needs the console's token, on every address")
      ->type_name("ADDR:PORT");
  app.add_option("--console-token-file", o.token_file,
                 "the console's token (first line: 16-128 of A-Z a-z 0-9 . _ ~ -; the file mode 0600).\n"
                 "Without it a random token is made at start and written to --console-token-out")
      ->type_name("FILE");
  app.add_option("--console-token-out", o.token_out,
                 "where the made token goes (a new file, mode 0600; default console.token beside the\n"
                 "run's outputs); open the console as http://ADDR:PORT/#token=TOKEN, tools/operator\n"
                 "--token-file FILE")
      ->type_name("FILE");
  app.add_option("--console-web", o.web_dir, "the console page's folder (default: the source tree's)")->type_name("DIR");
}

std::string console_token_beside(std::initializer_list<std::string_view> outputs) {
  for (std::string_view p : outputs) {
    if (p.empty()) continue;
    const std::size_t slash = p.rfind('/');
    return slash == std::string_view::npos ? std::string("console.token") : std::string(p.substr(0, slash + 1)) + "console.token";
  }
  return "console.token";
}

std::optional<std::string> start_console(const ConsoleCliOptions& o, std::string welcome, ConsoleEndpoint& c,
                                         const std::string& default_token_out) {
  ConsoleOptions co;
  if (o.address != "default") {
    auto a = parse_console_address(o.address);
    if (auto* e = std::get_if<std::string>(&a)) return "--console: " + *e;
    co.address = std::get<ConsoleAddress>(a);
  }
  if (!o.token_file.empty() && !o.token_out.empty())
    return "--console-token-out writes a token made at start; with --console-token-file none is made";
  if (!o.token_file.empty()) {
    if (auto err = read_token_file(o.token_file, co.token)) return "--console-token-file: " + *err;
    c.token_file = o.token_file;
  } else {
    if (auto err = make_console_token(co.token)) return "the console's token: " + *err;
    c.token_file = o.token_out.empty() ? default_token_out : o.token_out;
    if (auto err = write_token_file(c.token_file, co.token)) return "--console-token-out: " + *err;
  }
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
