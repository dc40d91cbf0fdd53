// firmware_reference: the firmware's bench (bench.hpp) built for Linux with the host's
// compiler and libraries — the reference the QEMU run of the image is held against
// (tests/firmware_test.py). Prints the VISION, ACTION and EXEC lines the image prints, and
// its TIMING line on this host's clock (the tick's cost beside the image's).
#include <cstddef>
#include <cstdio>
#include <new>
#include <string_view>

#include "control_host/executive.hpp"
#include "control_host/firmware/bench.hpp"
#include "control_host/line_vision.hpp"

namespace {

alignas(4) std::uint8_t g_frame[rig::firmware::kBenchFrameBytes];
rig::firmware::ExecutiveBenchStorage g_executive_bench;  // the port, the source, the executive
// The vision cases' LineVision (the executive has its own inside), constructed in run by
// placement: a LineVision has non-zero defaults, so a plain global would sit in .data and
// cost its 2 KB twice, once in RAM and once in flash for the initial copy.
alignas(rig::control::LineVision) std::byte g_vision_storage[sizeof(rig::control::LineVision)];

void stdout_line(std::string_view line) {
  std::fwrite(line.data(), 1, line.size(), stdout);
  std::fputc('\n', stdout);
}

}  // namespace

int main() {
  rig::firmware::BenchMemory memory{*new (g_vision_storage) rig::control::LineVision, g_frame};
  rig::firmware::run_vision_cases(memory, stdout_line, nullptr);
  rig::firmware::run_siphash_check(stdout_line);
  const bool ok = rig::firmware::run_executive(memory, g_executive_bench, nullptr, stdout_line, true);
  stdout_line(ok ? "DONE ok" : "DONE failed");
  return ok ? 0 : 1;
}
