#include "planning_host/console/operator_client.hpp"

#include <civetweb.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <optional>

#include <nlohmann/json.hpp>

#include "planning_host/console/console_server.hpp"
#include "planning_host/operator_command.hpp"
#include "util/cli.hpp"

namespace rig::planning {

namespace {

using nlohmann::json;

constexpr int kOk = 0, kBad = 1, kRefused = 2, kUnreachable = 3, kForbidden = 4;

const char* const kDescription =
    "usage: planning_host operator [--console ADDR:PORT] [--token-file FILE] [--json] COMMAND...\n"
    "\n"
    "Talks to a running `planning_host serve --console` (or `fleet-serve --console`: a command\n"
    "for one robot of the fleet names it first, `NAME: pause`; block, unblock and status need\n"
    "no name). COMMAND is one of\n"
    "  status                    present state, plan, DEQ_E, history, link (--json: the snapshot)\n"
    "  watch [--count N]         the event stream, one line per trace event (--json: every message)\n"
    "  pause | resume            stop / restart handing actions to the control host\n"
    "  block X,Y | unblock X,Y   a cell impassable / passable in the planner's model\n"
    "  goal X,Y,D                a new goal; the robot re-plans from where it is\n"
    "  criterion NAME            manhattan, euclidean, fewest-turns\n"
    "  rule remove NAME | rule restore NAME   go-ahead, turn-left, turn-right, turn-around\n"
    "  cancel                    retract every handed action the robot has not started\n"
    "  mode full|stream          plan the whole route first, or execute before planning completes\n"
    "  answer N CHOICE           answer question N\n"
    "--console defaults to $RIG_CONSOLE or 127.0.0.1:8470; --token-file (or\n"
    "$RIG_CONSOLE_TOKEN_FILE; tools/operator: out/demo/console.token, tools/demo's) holds the\n"
    "console's token, which every command, status and watch need (mode 0600).\n";
const char* const kFooter =
    "Exit status: 0 accepted (status/watch ran), 1 bad command or usage, 2 refused by the planner\n"
    "(the reason is printed), 3 console unreachable or no answer, 4 console token missing or wrong.\n";

struct Options {
  std::string console, token_file;
  bool json = false;
  double timeout_s = 15;
  int count = 0;
  std::vector<std::string> words;
};

int fail(int code, const std::string& what) {
  std::cerr << "planning_host operator: " << what << "\n";
  return code;
}

// The console refused the request (403: its token, or this client's Host): exit 4.
int forbidden(const std::string& body) {
  const json j = json::parse(body, nullptr, false);
  return fail(kForbidden, "refused by the console: " +
                              (j.is_object() && j.contains("error") && j["error"].is_string() ? j["error"].get<std::string>()
                                                                                                : std::string("403")));
}

struct Response {
  int status = 0;
  std::string body;
};

class Connection {
 public:
  Connection(const ConsoleAddress& a, std::string* error) {
    char err[256] = "";
    const std::string host = a.host == "localhost" ? "127.0.0.1" : a.host;
    conn_ = mg_connect_client(host.c_str(), a.port, 0, err, sizeof err);
    if (!conn_) *error = "cannot reach the console at " + a.host + ":" + std::to_string(a.port) + ": " + err;
  }
  ~Connection() {
    if (conn_) mg_close_connection(conn_);
  }
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;
  mg_connection* get() const { return conn_; }

  // Sends the request and reads the status line and headers.
  std::optional<int> exchange(const std::string& head, const std::string& body, int timeout_ms, std::string* error) {
    mg_printf(conn_, "%s", head.c_str());
    if (!body.empty()) mg_write(conn_, body.data(), body.size());
    char err[256] = "";
    if (mg_get_response(conn_, err, sizeof err, timeout_ms) < 0) {
      *error = std::string("no answer from the console: ") + err;
      return std::nullopt;
    }
    return mg_get_response_info(conn_)->status_code;
  }
  std::string read_all() {
    std::string out;
    char buf[4096];
    for (int n; (n = mg_read(conn_, buf, sizeof buf)) > 0;) out.append(buf, static_cast<std::size_t>(n));
    return out;
  }

 private:
  mg_connection* conn_ = nullptr;
};

std::string head(const char* method, const char* path, const ConsoleAddress& a, std::size_t length,
                 const std::string& token) {
  std::string h = std::string(method) + " " + path + " HTTP/1.1\r\nHost: " + a.host + ":" + std::to_string(a.port) +
                  "\r\nConnection: close\r\n";
  if (length) h += "Content-Type: text/plain\r\nContent-Length: " + std::to_string(length) + "\r\n";
  if (!token.empty()) h += "X-Console-Token: " + token + "\r\n";
  return h + "\r\n";
}

std::string state_text(const json& s) {
  if (!s.is_object()) return "-";
  return "S(" + std::to_string(s["x"].get<int>()) + "," + std::to_string(s["y"].get<int>()) + "," +
         s["dir"].get<std::string>() + ")";
}

void print_robot_status(const json& snap) {
  const json& p = snap["planner"];
  if (!p.is_object()) {
    std::cout << "no snapshot yet (the planner has not published)\n";
    return;
  }
  std::cout << "planner: " << p["status"].get<std::string>() << ", present " << state_text(p["present"]) << ", goal "
            << state_text(p["goal"]) << ", mode " << p["mode"].get<std::string>() << ", criterion "
            << p["criterion"].get<std::string>() << ", hand-over " << (p["paused"].get<bool>() ? "paused" : "on") << "\n";
  if (p["estimate"].is_object()) std::cout << "estimate: " << p["estimate"]["text"].get<std::string>() << "\n";
  std::cout << "route:";
  for (const auto& s : snap["route"]) std::cout << " " << state_text(s);
  std::cout << "\n";
  for (const auto& e : snap["deq_e"])
    std::cout << "  DEQ_E #" << e["id"].get<unsigned>() << ": " << state_text(e["state"]) << " "
              << e["action"].get<std::string>() << " -> " << state_text(e["target"]) << ": "
              << e["status"].get<std::string>() << "\n";
  for (const auto& h : snap["history"])
    std::cout << "  history: (" << h["cell"][0].get<int>() << "," << h["cell"][1].get<int>() << ") impassable ("
              << h["source"].get<std::string>() << ", " << h["reason"].get<std::string>() << ")\n";
  const json& l = snap["link"];
  std::cout << "link: " << l["state"].get<std::string>();
  if (l.contains("frames_sent"))
    std::cout << ", " << l["frames_sent"].get<std::uint64_t>() << " frames sent, " << l["frames_received"].get<std::uint64_t>()
              << " received, " << l["frames_retransmitted"].get<std::uint64_t>() << " retransmitted";
  std::cout << "\n";
}

// A fleet's snapshot: the fleet's counts, then each robot (or only `robot`) as one robot's.
void print_fleet_status(const json& snap, const std::string& robot) {
  const json& f = snap["fleet"];
  std::cout << "fleet: " << snap["robots"].size() << " robots, plan " << f["plans"].get<std::uint64_t>() << ", "
            << f["waits_for_others"].get<std::uint64_t>() << " waits for another robot"
            << (f["replan_due"].get<bool>() ? ", re-plan due" : "") << (f["finished"].get<bool>() ? ", finished" : "") << "\n";
  for (const auto& r : snap["robots"]) {
    if (!robot.empty() && r["name"] != robot) continue;
    const json& q = r["fleet"];
    std::cout << "robot " << r["name"].get<std::string>() << " (node " << r["node"].get<int>() << "): step "
              << q["step"].get<std::size_t>() << "/" << q["steps"].get<std::size_t>() << ", "
              << (q["at_goal"].get<bool>() ? "at goal" : q["phase"].get<std::string>()) << ", goal "
              << q["goal"].get<std::string>();
    for (const auto& w : q["waits_for"])
      std::cout << ", waits for " << w["robot"].get<std::string>() << "#" << w["step"].get<int>();
    std::cout << "\n";
    print_robot_status(r["robot"]);
  }
}

void print_status(const json& snap, const std::string& robot) {
  if (snap.contains("robots")) print_fleet_status(snap, robot);
  else print_robot_status(snap);
}

int do_status(const ConsoleAddress& a, const Options& o, const std::string& token, const std::string& robot) {
  std::string err;
  Connection c(a, &err);
  if (!c.get()) return fail(kUnreachable, err);
  const auto status = c.exchange(head("GET", "/api/status", a, 0, token), "", static_cast<int>(o.timeout_s * 1000), &err);
  if (!status) return fail(kUnreachable, err);
  const std::string body = c.read_all();
  if (*status == 403) return forbidden(body);
  const json snap = json::parse(body, nullptr, false);
  if (*status != 200 || snap.is_discarded()) return fail(kUnreachable, "the console answered " + std::to_string(*status));
  if (o.json) std::cout << body << "\n";
  else print_status(snap, robot);
  return kOk;
}

// One message of the stream; true when --count trace events have been printed.
bool print_message(const std::string& line, const Options& o, int& events) {
  const json m = json::parse(line, nullptr, false);
  if (m.is_discarded() || !m.contains("type")) return false;
  const std::string type = m["type"].get<std::string>();
  if (o.json) std::cout << line << "\n";
  else if (type == "event")
    std::cout << (m.contains("robot") ? "[" + m["robot"].get<std::string>() + "] " : std::string()) << m["seq"].get<std::uint64_t>()
              << ": " << m["text"].get<std::string>() << "\n";
  else if (type == "answer")
    std::cout << "operator " << m["command"].get<std::string>() << ": "
              << (m["accepted"].get<bool>() ? "accepted" : "refused") << ": " << m["text"].get<std::string>() << "\n";
  std::cout.flush();
  return type == "event" && o.count > 0 && ++events >= o.count;
}

int do_watch(const ConsoleAddress& a, const Options& o, const std::string& token) {
  std::string err;
  Connection c(a, &err);
  if (!c.get()) return fail(kUnreachable, err);
  const auto status = c.exchange(head("GET", "/api/watch", a, 0, token), "", static_cast<int>(o.timeout_s * 1000), &err);
  if (!status) return fail(kUnreachable, err);
  if (*status == 403) return forbidden(c.read_all());
  if (*status != 200) return fail(kUnreachable, "the console answered " + std::to_string(*status) + ": " + c.read_all());
  std::string pending;
  char buf[4096];
  int events = 0;
  for (int n; (n = mg_read(c.get(), buf, sizeof buf)) > 0;) {
    pending.append(buf, static_cast<std::size_t>(n));
    for (std::size_t nl; (nl = pending.find('\n')) != std::string::npos;) {
      const std::string line = pending.substr(0, nl);
      pending.erase(0, nl + 1);
      if (!line.empty() && print_message(line, o, events)) return kOk;
    }
  }
  return kOk;  // the planning host ended the stream: the run is over
}

int do_command(const ConsoleAddress& a, const Options& o, const std::string& token, const std::string& line) {
  std::string err;
  Connection c(a, &err);
  if (!c.get()) return fail(kUnreachable, err);
  const auto status = c.exchange(head("POST", "/api/command", a, line.size(), token), line,
                                 static_cast<int>(o.timeout_s * 1000), &err);
  if (!status) return fail(kUnreachable, err);
  const std::string body = c.read_all();
  const json j = json::parse(body, nullptr, false);
  if (j.is_discarded()) return fail(kUnreachable, "the console answered " + std::to_string(*status) + " without JSON");
  if (j.contains("error")) {
    const int code = *status == 403 ? kForbidden : (*status == 400 || *status == 413) ? kBad : kUnreachable;
    return fail(code, "'" + line + "': " + j["error"].get<std::string>());
  }
  const bool accepted = j.value("accepted", false);
  if (o.json) std::cout << body << "\n";
  else std::cout << j.value("command", line) << ": " << (accepted ? "accepted" : "refused") << ": "
                 << j.value("text", "") << "\n";
  return accepted ? kOk : kRefused;
}

}  // namespace

int run_operator_command(const std::vector<std::string>& args) {
  Options o;
  if (const char* e = std::getenv("RIG_CONSOLE")) o.console = e;
  if (const char* e = std::getenv("RIG_CONSOLE_TOKEN_FILE")) o.token_file = e;
  if (o.console.empty()) o.console = "127.0.0.1:" + std::to_string(kDefaultConsolePort);
  CLI::App app{"", "planning_host operator"};
  cli::configure(app, kDescription, kFooter);
  app.add_option("--console", o.console, "the console's ADDR:PORT")->type_name("ADDR:PORT");
  app.add_option("--token-file", o.token_file, "the console token's file")->type_name("FILE");
  app.add_flag("--json", o.json, "machine-readable output");
  app.add_option("--timeout", o.timeout_s, "seconds to wait for an answer (default 15)")->type_name("S")
      ->check(CLI::PositiveNumber);
  app.add_option("--count", o.count, "watch: stop after N trace events")->type_name("N")->check(CLI::NonNegativeNumber);
  app.add_option("command", o.words, "the command and its arguments")->required();
  if (const auto status = cli::parse(app, args, kBad)) return *status;
  auto addr = parse_console_address(o.console);
  if (auto* e = std::get_if<std::string>(&addr)) return fail(kBad, "--console: " + *e);
  const ConsoleAddress a = std::get<ConsoleAddress>(addr);
  std::string line;
  for (const auto& w : o.words) line += (line.empty() ? "" : " ") + w;
  const bool watch = line == "watch";
  const auto parsed = parse_operator_command(watch ? "status" : line);
  if (const auto* e = std::get_if<std::string>(&parsed)) return fail(kBad, *e);
  // Without a token the console answers nothing but its page: say so here, not as a 403.
  if (o.token_file.empty())
    return fail(kForbidden, "no console token: give --token-file FILE (tools/demo writes OUT/console.token; "
                            "planning_host serve, its --console-token-out)");
  std::string token;
  if (auto err = read_token_file(o.token_file, token)) return fail(kForbidden, "--token-file: " + *err);
  mg_init_library(0);
  const auto& cmd = std::get<OperatorCommand>(parsed);
  const int rc = watch                                ? do_watch(a, o, token)
                 : cmd.verb == OperatorVerb::Status ? do_status(a, o, token, cmd.robot)
                                                      : do_command(a, o, token, line);
  mg_exit_library();
  return rc;
}

}  // namespace rig::planning
