// board: what the firmware asks of the board it runs on — the console (a UART), the
// clock, the watchdog and the record of why the last reset happened. The only code that
// knows a board's registers is its folder (control_host/board/<board>/, one per board; the
// build picks one with RIG_BOARD); everything above this header is the same code that
// builds for Linux.
//
// Contract: board::init() is called once by main() before anything else here. Interrupts
// only queue (the console's receive interrupt fills a fixed ring, the tick interrupt counts);
// everything else runs in the one thread of control, which never waits except in
// wait_for_interrupt(). No call allocates.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

namespace rig::board {

// Why the board last reset, kept across a reset in RAM that start-up never initialises
// (a fixed, checksummed record; see the board's README for where it lives).
enum class ResetCause : std::uint8_t {
  PowerOn = 0,         // no valid record: first start since power was applied
  HardFault = 1,       // the fault handler recorded a fault (cfsr/hfsr/pc say which)
  Watchdog = 2,        // the watchdog was not kicked in time (pc: where the code was)
  UnexpectedIrq = 3,   // an interrupt with no handler (irq says which)
  Requested = 4,       // the firmware asked for a reset (system_reset())
  Unrecorded = 5,      // a reset that left no record (reset pin, debugger, lock-up)
  Assert = 6,          // an assert() failed (pc holds its line; the console has the text)
  Abort = 7,           // abort(), or operator delete (never legitimate: there is no heap)
};
const char* reset_cause_name(ResetCause c);

struct ResetRecord {
  ResetCause cause = ResetCause::PowerOn;
  std::uint32_t cfsr = 0;   // Configurable Fault Status Register at the fault
  std::uint32_t hfsr = 0;   // HardFault Status Register
  std::uint32_t pc = 0;     // stacked program counter of the interrupted code
  std::uint32_t lr = 0;     // stacked link register
  std::uint32_t irq = 0;    // exception number (IPSR) that recorded it
  std::uint32_t resets = 0; // resets recorded since power-on
};

void init();
const char* name();        // "lm3s6965evb"

// The reset record as found at start-up (the record itself is then re-armed).
const ResetRecord& last_reset();
// Records `Requested` and resets; does not return.
[[noreturn]] void system_reset();
// Executes an undefined instruction: the fault handler records it and resets (for tests).
[[noreturn]] void provoke_hard_fault();

// Serial lines: polled transmit (blocks while the UART's FIFO is full), interrupt-driven
// receive into a fixed ring. Nothing is dropped: a full ring stops taking bytes until a
// read makes room (the sender waits); *_rx_stalls counts the times that happened.
// The console (UART0 on lm3s6965evb): the run's text, one-letter test commands.
void console_write(const char* text, std::size_t n);
std::size_t console_read(char* out, std::size_t max);  // non-blocking; bytes copied
std::uint32_t console_rx_stalls();
// The CAN channel's serial line (UART1 on lm3s6965evb): slcan to the host's slcand and
// kernel driver (link/slcan.hpp, PROTOCOL.md §16).
void can_serial_write(const char* bytes, std::size_t n);
std::size_t can_serial_read(char* out, std::size_t max);  // non-blocking; bytes copied
std::uint32_t can_serial_rx_stalls();
// The robot's port (UART2 on lm3s6965evb): hal/port_wire.hpp's framed stream to the robot
// process (firmware_sim's robot), which QEMU connects to its serial socket.
void robot_serial_write(const char* bytes, std::size_t n);
std::size_t robot_serial_read(char* out, std::size_t max);  // non-blocking; bytes copied
std::uint32_t robot_serial_rx_stalls();

// The configuration sector: flash the image only reads, written by the flashing tool
// (control_host/firmware/control_config.hpp says what it holds).
std::span<const std::uint8_t> config_sector();

// Monotonic microseconds since init() (the system tick counts milliseconds; the counter
// within one gives the rest).
std::uint64_t now_us();
std::uint32_t core_clock_hz();

// The watchdog resets the board unless kicked within its timeout.
void watchdog_kick();
std::uint32_t watchdog_timeout_ms();

// Sleeps until the next interrupt (the system tick comes every millisecond).
void wait_for_interrupt();

// Main stack: its size (a link-time constant) and the most of it ever used (the unused
// part keeps the pattern start-up painted it with).
std::size_t stack_bytes();
std::size_t stack_peak_bytes();

}  // namespace rig::board
