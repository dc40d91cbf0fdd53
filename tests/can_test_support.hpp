// Helpers shared by the `can` tests (real SocketCAN). They run as root where vcan0 exists:
// natively on a kernel with vcan, or inside tools/canvm. A test that cannot get CAN fails
// (never skips): require_vcan0() is an ASSERT.
#pragma once

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "link/candump_log.hpp"
#include "link/endpoint_loop.hpp"
#include "link/socketcan_transport.hpp"

namespace rig::test {

// Generous: the VM runs ~8x slower on a shared, emulated CPU.
inline constexpr int kReceiveTimeout_ms = 10000;

inline std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) {
    if (c == '\'') {
      q += "'\\''";
    } else {
      q += c;
    }
  }
  return q + "'";
}

// A directory for a test's scratch files on a local tmpfs: /dev/shm (tools/canvm mounts one;
// ordinary Linux has one), else /tmp. Inside the VM /tmp is the host's, shared over 9p, where
// candump's buffered output was seen cut short; tmpfs keeps child-process files exact.
inline std::string scratch_path(const std::string& name) {
  const char* dir = ::access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp";
  return std::string(dir) + "/" + name + "-" + std::to_string(::getpid());
}

// Runs a shell command; returns its exit status (-1 when it did not exit normally).
inline int sh(const std::string& command) {
  const int st = std::system(command.c_str());
  return (st != -1 && WIFEXITED(st)) ? WEXITSTATUS(st) : -1;
}

inline std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Fails the calling test loudly when vcan0 is not usable.
#define RIG_REQUIRE_CAN(iface)                                                           \
  do {                                                                                   \
    const ::rig::link::SocketCanTransport probe_(iface);                                 \
    if (!probe_.is_open())                                                               \
      FAIL() << "this `can` test needs real SocketCAN (" << iface                        \
             << "): " << probe_.open_error()                                             \
             << "\nrun it inside tools/canvm or on a kernel with vcan";                  \
  } while (0)

// Creates interfaces for one test and removes them afterwards (root only).
class ScopedLink {
 public:
  ScopedLink() = default;
  ScopedLink(const ScopedLink&) = delete;
  ScopedLink& operator=(const ScopedLink&) = delete;
  ~ScopedLink() {
    for (const std::string& name : names_) sh("ip link del dev " + name + " 2>/dev/null");
  }
  // `ip link add dev NAME type vcan`, up unless up=false. false when ip failed.
  bool add_vcan(const std::string& name, bool up = true) {
    sh("ip link del dev " + name + " 2>/dev/null");
    if (sh("ip link add dev " + name + " type vcan") != 0) return false;
    names_.push_back(name);
    return !up || sh("ip link set up dev " + name) == 0;
  }
  // A vxcan pair (a "cable"): frames sent on one end arrive on the other, after that
  // end's qdisc, so netem on `a` acts on what `b` receives.
  bool add_vxcan_pair(const std::string& a, const std::string& b) {
    sh("ip link del dev " + a + " 2>/dev/null");
    if (sh("ip link add dev " + a + " type vxcan peer name " + b) != 0) return false;
    names_.push_back(a);  // deleting one end deletes both
    return sh("ip link set up dev " + a) == 0 && sh("ip link set up dev " + b) == 0;
  }

 private:
  std::vector<std::string> names_;
};

// A command (PATH searched) as a child process, its stdout (and with `with_stderr` its
// stderr) written to `path`. interrupt() ends it with SIGINT and returns its exit status
// (-1 when it did not exit normally); the destructor does so if nobody did.
class OutputChild {
 public:
  OutputChild(std::vector<std::string> args, std::string path, bool with_stderr = false) : path_(std::move(path)) {
    pid_ = ::fork();
    if (pid_ == 0) {
      std::FILE* out = std::freopen(path_.c_str(), "w", stdout);
      if (out == nullptr) ::_exit(127);
      if (with_stderr && ::dup2(::fileno(out), STDERR_FILENO) < 0) ::_exit(127);
      std::vector<char*> argv;
      for (std::string& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      ::execvp(argv[0], argv.data());
      ::_exit(127);
    }
  }
  OutputChild(const OutputChild&) = delete;
  OutputChild& operator=(const OutputChild&) = delete;
  ~OutputChild() { interrupt(); }
  bool started() const { return pid_ > 0; }
  pid_t pid() const { return pid_; }
  const std::string& path() const { return path_; }
  std::string output() const { return read_file(path_); }
  int interrupt() {
    if (pid_ > 0 && !stopped_) {
      ::kill(pid_, SIGINT);
      ::waitpid(pid_, &status_, 0);
      stopped_ = true;
    }
    return stopped_ && WIFEXITED(status_) ? WEXITSTATUS(status_) : -1;
  }

 private:
  std::string path_;
  pid_t pid_ = -1;
  bool stopped_ = false;
  int status_ = 0;
};

// Polls `done` every 20 ms until it holds or timeout_ms passes; returns its last value.
// For waiting on a state (a line in a file), not for a time.
template <class Done>
bool wait_until(Done&& done, int timeout_ms = kReceiveTimeout_ms) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (!done()) {
    if (std::chrono::steady_clock::now() >= end) return done();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return true;
}

// `candump -L IFACE...` as a child process writing to a file; stop() ends it with SIGINT
// (candump flushes and exits) and returns the captured log.
class CandumpCapture {
 public:
  // -r: a large socket receive buffer (SO_RCVBUFFORCE as root), so a candump starved of
  // CPU in the slow VM does not drop a burst.
  CandumpCapture(const std::vector<std::string>& interfaces, std::string path)
      : child_(with_interfaces({"candump", "-L", "-r", "8388608"}, interfaces), std::move(path)) {
    wait_until_listening();
  }
  bool started() const { return child_.started(); }
  std::string stop() {
    if (!stopped_) {
      std::this_thread::sleep_for(std::chrono::milliseconds(500));  // let it read the tail
      child_.interrupt();
      stopped_ = true;
    }
    return child_.output();
  }

 private:
  // candump has bound its sockets once it sleeps in select(2): its kernel wait channel
  // (/proc/PID/wchan) names a select or poll function. Polled for that state, capped at
  // kReceiveTimeout_ms (a candump that never gets there: the test's frame counts fail).
  void wait_until_listening() {
    const std::string wchan = "/proc/" + std::to_string(child_.pid()) + "/wchan";
    for (int waited_ms = 0; child_.started() && waited_ms < kReceiveTimeout_ms; waited_ms += 5) {
      const std::string w = read_file(wchan);
      if (w.find("select") != std::string::npos || w.find("poll") != std::string::npos) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  static std::vector<std::string> with_interfaces(std::vector<std::string> args,
                                                  const std::vector<std::string>& interfaces) {
    args.insert(args.end(), interfaces.begin(), interfaces.end());
    return args;
  }
  OutputChild child_;
  bool stopped_ = false;
};

// can-utils' slcand in the foreground (-F) on serial device `tty`, making the interface
// `iface` with the channel opened (-o) at 500 kbit/s (-s6); stopped (SIGTERM) at the end.
class Slcand {
 public:
  Slcand(const std::string& tty, const std::string& iface) : iface_(iface) {
    pid_ = ::fork();
    if (pid_ == 0) {
      ::execlp("slcand", "slcand", "-o", "-s6", "-F", tty.c_str(), iface.c_str(), nullptr);
      ::_exit(127);
    }
  }
  ~Slcand() {
    if (running()) ::kill(pid_, SIGTERM);
    if (pid_ > 0) ::waitpid(pid_, nullptr, 0);
  }
  Slcand(const Slcand&) = delete;
  Slcand& operator=(const Slcand&) = delete;
  bool interface_exists() const { return ::access(("/sys/class/net/" + iface_).c_str(), F_OK) == 0; }
  // False once slcand has exited (reaped here).
  bool running() {
    if (pid_ > 0 && !exited_ && ::waitpid(pid_, nullptr, WNOHANG) == pid_) exited_ = true;
    return pid_ > 0 && !exited_;
  }

 private:
  std::string iface_;
  pid_t pid_ = -1;
  bool exited_ = false;
};

// Starts `sh -c command` and keeps the endpoints running until it exits (or timeout_us
// passes: the child is killed). Returns its exit status, -1 when killed or not exited.
inline int run_while_pumping(link::EndpointLoop& loop, const std::string& command,
                             std::uint64_t timeout_us = 120'000'000) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  if (pid < 0) return -1;
  int status = 0;
  bool exited = false;
  loop.run_until(
      [&] {
        if (!exited && ::waitpid(pid, &status, WNOHANG) == pid) exited = true;
        return exited;
      },
      timeout_us);
  if (!exited) {
    ::kill(pid, SIGKILL);
    ::waitpid(pid, &status, 0);
    return -1;
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// "103#0011223344556677" as cansend takes it (11-bit data frames only).
inline std::string cansend_arg(const link::CanFrame& f) {
  char b[32];
  int n = std::snprintf(b, sizeof b, "%03X#", f.id & 0x7FFu);
  for (int i = 0; i < f.len; ++i) n += std::snprintf(b + n, sizeof b - n, "%02X", f.data[i]);
  return b;
}

// Parses a whole candump log; a malformed line fails the test.
inline std::vector<link::CandumpRecord> parse_log(const std::string& text,
                                                  std::vector<std::string>& storage) {
  std::vector<link::CandumpRecord> out;
  std::istringstream in(text);
  std::string line;
  storage.clear();
  std::vector<std::string> lines;
  while (std::getline(in, line)) {
    if (!line.empty()) lines.push_back(line);
  }
  storage = std::move(lines);  // records view into these strings
  for (std::size_t i = 0; i < storage.size(); ++i) {
    link::CandumpParseError e;
    auto rec = link::parse_candump_line(storage[i], e);
    EXPECT_TRUE(rec.has_value()) << "candump line " << i + 1 << " col " << e.column << ": "
                                 << e.message << ": " << storage[i];
    if (rec) out.push_back(*rec);
  }
  return out;
}

}  // namespace rig::test
