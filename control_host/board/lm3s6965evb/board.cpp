// Board support of the Stellaris LM3S6965 evaluation board (QEMU's lm3s6965evb): UART0 as
// the console, SysTick as the clock, watchdog timer 0, and the reset record.
#include <atomic>
#include <cstddef>
#include <cstdint>

#include "board_internal.hpp"
#include "registers.hpp"

using namespace rig::board::lm3s6965;

extern "C" {
extern std::uint32_t __stack_top[], __stack_bottom[];
extern std::uint32_t __reset_record[];  // RESET_RECORD_BYTES outside every section
void SysTick_Handler();
void UART0_Handler();
}

namespace rig::board {
namespace {

// ---- reset record --------------------------------------------------------------------
// In RAM that neither the loader nor start-up writes; valid when magic and check agree.
struct StoredRecord {
  std::uint32_t magic;
  ResetRecord record;
  std::uint32_t check;  // ~(magic ^ every word of record)
};
constexpr std::uint32_t kRecordMagic = 0x52535452;  // "RSTR"
constexpr std::size_t kResetRecordBytes = 64;       // RESET_RECORD_BYTES in lm3s6965evb.ld
static_assert(sizeof(StoredRecord) <= kResetRecordBytes, "the reset record outgrew its region");
static_assert(sizeof(ResetRecord) % 4 == 0);

StoredRecord& stored() { return *reinterpret_cast<StoredRecord*>(__reset_record); }

std::uint32_t record_check(const StoredRecord& s) {
  const auto* w = reinterpret_cast<const volatile std::uint32_t*>(&s.record);
  std::uint32_t c = s.magic;
  for (std::size_t i = 0; i < sizeof(ResetRecord) / 4; ++i) c ^= w[i] + 0x9E3779B9u * (i + 1);
  return ~c;
}

void store(const ResetRecord& r) {
  StoredRecord& s = stored();
  s.magic = kRecordMagic;
  s.record = r;
  s.check = record_check(s);
}

ResetRecord g_last_reset;

// ---- console -------------------------------------------------------------------------
// Receive ring, filled by UART0_Handler only, drained by console_read only (one producer,
// one consumer: the indices need no lock). Size: the console carries one-letter commands;
// 32 bytes hold two full PL011 receive FIFOs (16 each), so a burst the interrupt empties
// twice before main reads never overflows.
constexpr std::size_t kPl011FifoBytes = 16;
constexpr std::size_t kRxRingBytes = 2 * kPl011FifoBytes;
static_assert((kRxRingBytes & (kRxRingBytes - 1)) == 0, "ring indices wrap by masking");
std::uint8_t g_rx_ring[kRxRingBytes];
std::atomic<std::uint32_t> g_rx_head{0};  // written by the interrupt
std::atomic<std::uint32_t> g_rx_tail{0};  // written by console_read
std::atomic<std::uint32_t> g_rx_dropped{0};

// ---- clock ---------------------------------------------------------------------------
constexpr std::uint32_t kSysTickHz = 1000;
constexpr std::uint32_t kSysTickReload = kCoreClockHz / kSysTickHz - 1;
static_assert(kCoreClockHz % kSysTickHz == 0 && kSysTickReload < (1u << 24), "SysTick is 24 bits");
std::atomic<std::uint32_t> g_ms{0};

// ---- watchdog ------------------------------------------------------------------------
// Time-out: four executive ticks (50 ms each) — a tick that stalls for that long is a
// hang, not an overrun. The first time-out's interrupt records and resets at once.
constexpr std::uint32_t kWatchdogTimeoutMs = 200;
static_assert(static_cast<std::uint64_t>(kCoreClockHz) / 1000 * kWatchdogTimeoutMs < (1ull << 32));

// Read-modify-write of a register (C++20 deprecates compound assignment to a volatile).
void set_bits(std::uint32_t address, std::uint32_t bits) { reg(address) = reg(address) | bits; }

void nvic_enable(int irq) { reg(kNvicIser0 + 4 * static_cast<std::uint32_t>(irq / 32)) = 1u << (irq % 32); }

}  // namespace

const char* reset_cause_name(ResetCause c) {
  switch (c) {
    case ResetCause::PowerOn: return "power-on";
    case ResetCause::HardFault: return "hard-fault";
    case ResetCause::Watchdog: return "watchdog";
    case ResetCause::UnexpectedIrq: return "unexpected-irq";
    case ResetCause::Requested: return "requested";
    case ResetCause::Unrecorded: return "unrecorded";
    case ResetCause::Assert: return "assert";
    case ResetCause::Abort: return "abort";
  }
  return "?";
}

[[noreturn]] void record_and_reset(const ResetRecord& r) {
  ResetRecord copy = r;
  copy.resets = g_last_reset.resets + 1;
  store(copy);
  asm volatile("dsb" ::: "memory");
  reg(kScbAircr) = kAircrSysResetReq;
  asm volatile("dsb" ::: "memory");
  for (;;) {}
}

void init() {
  // Why the last reset happened; then arm the record as "unrecorded" until something
  // writes a cause, so a reset that records none is told from a power-on.
  const StoredRecord& s = stored();
  if (s.magic == kRecordMagic && s.check == record_check(s)) {
    g_last_reset = s.record;
  } else {
    g_last_reset = ResetRecord{};
  }
  ResetRecord armed;
  armed.cause = ResetCause::Unrecorded;
  armed.resets = g_last_reset.resets + 1;
  store(armed);

  set_bits(kRcgc0, kRcgc0Wdt);
  set_bits(kRcgc1, kRcgc1Uart0);
  set_bits(kRcgc2, kRcgc2GpioA);
  set_bits(kGpioAfsel, 0x3);
  set_bits(kGpioDen, 0x3);

  // UART0: 115200 8N1 from the core clock (divisor = clock / (16 * baud), 6-bit fraction).
  constexpr std::uint32_t kBaud = 115200;
  constexpr std::uint32_t kDiv64 = (kCoreClockHz * 4 + kBaud / 2) / kBaud;  // 64 * divisor
  reg(kUartCtl) = 0;
  reg(kUartIbrd) = kDiv64 / 64;
  reg(kUartFbrd) = kDiv64 % 64;
  reg(kUartLcrh) = (3u << 5) | (1u << 4);  // 8 bits, FIFOs on
  reg(kUartIm) = kUartImRx;
  reg(kUartCtl) = (1u << 0) | (1u << 8) | (1u << 9);
  nvic_enable(kIrqUart0);

  reg(kSysTickLoad) = kSysTickReload;
  reg(kSysTickVal) = 0;
  reg(kSysTickCtrl) = 0x7;  // core clock, interrupt, enable

  reg(kWdtLock) = kWdtUnlockKey;
  reg(kWdtLoad) = kCoreClockHz / 1000 * kWatchdogTimeoutMs;
  reg(kWdtCtl) = 0x3;  // interrupt, then reset
  reg(kWdtLock) = 0;
  nvic_enable(kIrqWatchdog);
}

const char* name() { return "lm3s6965evb"; }
const ResetRecord& last_reset() { return g_last_reset; }

[[noreturn]] void system_reset() {
  ResetRecord r;
  r.cause = ResetCause::Requested;
  record_and_reset(r);
}

[[noreturn]] void provoke_hard_fault() {
  asm volatile("udf #0");
  for (;;) {}
}

void console_write(const char* text, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    while (reg(kUartFr) & kUartFrTxff) {}
    reg(kUartDr) = static_cast<std::uint8_t>(text[i]);
  }
}

std::size_t console_read(char* out, std::size_t max) {
  std::size_t n = 0;
  std::uint32_t tail = g_rx_tail.load(std::memory_order_relaxed);
  const std::uint32_t head = g_rx_head.load(std::memory_order_acquire);
  while (n < max && tail != head) {
    out[n++] = static_cast<char>(g_rx_ring[tail % kRxRingBytes]);
    ++tail;
  }
  g_rx_tail.store(tail, std::memory_order_release);
  return n;
}

std::uint32_t console_rx_dropped() { return g_rx_dropped.load(std::memory_order_relaxed); }

std::uint64_t now_us() {
  // With interrupts masked, a SysTick wrap not yet counted shows as PENDSTSET; the counter
  // is then read again after the wrap. PRIMASK is restored, not cleared: callable with
  // interrupts already masked.
  std::uint32_t primask;
  asm volatile("mrs %0, primask\n cpsid i" : "=r"(primask)::"memory");
  std::uint64_t ms = g_ms.load(std::memory_order_relaxed);
  std::uint32_t val = reg(kSysTickVal);
  if (reg(kScbIcsr) & kIcsrPendStSet) {
    ++ms;
    val = reg(kSysTickVal);
  }
  asm volatile("msr primask, %0" ::"r"(primask) : "memory");
  constexpr std::uint32_t kCyclesPerMs = kSysTickReload + 1;
  return ms * 1000 + static_cast<std::uint64_t>(kSysTickReload - val) * 1000 / kCyclesPerMs;
}

std::uint32_t core_clock_hz() { return kCoreClockHz; }

// The watchdog's registers stay locked between kicks (a runaway write cannot stop it).
void watchdog_kick() {
  reg(kWdtLock) = kWdtUnlockKey;
  reg(kWdtIcr) = 1;
  reg(kWdtLock) = 0;
}
std::uint32_t watchdog_timeout_ms() { return kWatchdogTimeoutMs; }

void wait_for_interrupt() { asm volatile("wfi" ::: "memory"); }

std::size_t stack_bytes() {
  return static_cast<std::size_t>(reinterpret_cast<std::uintptr_t>(__stack_top) -
                                  reinterpret_cast<std::uintptr_t>(__stack_bottom));
}

std::size_t stack_peak_bytes() {
  const std::uint32_t* p = __stack_bottom;
  while (p < __stack_top && *p == kStackPaint) ++p;
  return static_cast<std::size_t>(reinterpret_cast<std::uintptr_t>(__stack_top) -
                                  reinterpret_cast<std::uintptr_t>(p));
}

}  // namespace rig::board

// ---- interrupt handlers: they only queue ---------------------------------------------
extern "C" void SysTick_Handler() {
  rig::board::g_ms.store(rig::board::g_ms.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
}

extern "C" void UART0_Handler() {
  using namespace rig::board;
  std::uint32_t head = g_rx_head.load(std::memory_order_relaxed);
  const std::uint32_t tail = g_rx_tail.load(std::memory_order_acquire);
  while (!(reg(kUartFr) & kUartFrRxfe)) {
    const auto byte = static_cast<std::uint8_t>(reg(kUartDr));
    if (head - tail < kRxRingBytes) {
      g_rx_ring[head % kRxRingBytes] = byte;
      ++head;
    } else {
      g_rx_dropped.store(g_rx_dropped.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
    }
  }
  reg(kUartIcr) = kUartImRx;
  g_rx_head.store(head, std::memory_order_release);
}
