// Board support of the Stellaris LM3S6965 evaluation board (QEMU's lm3s6965evb): UART0 as
// the console, UART1 as the CAN channel's slcan line, UART2 as the robot's port, SysTick as
// the clock, watchdog timer 0, the reset record and the configuration sector.
#include <atomic>
#include <cstddef>
#include <cstdint>

#include "board_internal.hpp"
#include "registers.hpp"

using namespace rig::board::lm3s6965;

extern "C" {
extern std::uint32_t __stack_top[], __stack_bottom[];
extern std::uint32_t __reset_record[];  // RESET_RECORD_BYTES outside every section
extern const std::uint8_t __config_sector[], __config_sector_end[];  // the flash sector it names
void SysTick_Handler();
void UART0_Handler();
void UART1_Handler();
void UART2_Handler();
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

// ---- serial lines --------------------------------------------------------------------
// A PL011 with an interrupt-driven receive ring: filled by its interrupt only, drained by
// serial_read only (one producer, one consumer: the indices need no lock). A full ring is
// never overrun: the interrupt masks itself and leaves the bytes in the UART's FIFO, and
// the next read unmasks it — flow control, so a sender that outruns the firmware waits
// (QEMU's serial back-end holds the bytes; on a board, RTS/CTS would).
constexpr std::size_t kPl011FifoBytes = 16;
// The base address is a template argument, so that a Uart is all zeros at start-up and
// sits in .bss (a member initialised to it would put the whole ring in .data: RAM and flash).
template <std::uint32_t Base, std::size_t RingBytes>
struct Uart {
  static_assert((RingBytes & (RingBytes - 1)) == 0, "ring indices wrap by masking");
  static constexpr std::uint32_t base = Base;
  static constexpr std::size_t kRingBytes = RingBytes;
  std::uint8_t ring[RingBytes];
  std::atomic<std::uint32_t> head{0};     // written by the interrupt
  std::atomic<std::uint32_t> tail{0};     // written by serial_read
  std::atomic<std::uint32_t> stalls{0};   // times the ring filled and the interrupt masked itself
  std::atomic<bool> masked{false};
};
// The console carries one-letter commands: two FIFOs' worth.
Uart<kUart0, 2 * kPl011FifoBytes> g_console;
// The slcan line: the host's driver sends at most the session's window of frames
// (link::kTxWindow = 16, each line at most link::kSlcanMaxLine = 27 bytes) and their Acks
// before it must wait for ours; 512 bytes hold that (432), so a window never stalls it.
constexpr std::size_t kCanSerialRingBytes = 512;
static_assert(kCanSerialRingBytes >= 16 * 27);
Uart<kUart1, kCanSerialRingBytes> g_can_serial;
// The robot's port: a Step's reply (a PortReply and a camera frame, 140 + 3072 bytes for the
// 64 x 48 camera) arrives while the firmware reads it in a loop (StreamHardwarePort), so
// the ring only bridges the gaps between reads; flow control holds the rest. 512 bytes
// are 32 PL011 FIFOs.
constexpr std::size_t kRobotSerialRingBytes = 512;
Uart<kUart2, kRobotSerialRingBytes> g_robot_serial;

void set_bits(std::uint32_t address, std::uint32_t bits);

template <class U>
void uart_init(U& u) {
  // 115200 8N1 from the core clock (divisor = clock / (16 * baud), 6-bit fraction).
  constexpr std::uint32_t kBaud = 115200;
  constexpr std::uint32_t kDiv64 = (kCoreClockHz * 4 + kBaud / 2) / kBaud;  // 64 * divisor
  reg(u.base + kUartCtl) = 0;
  reg(u.base + kUartIbrd) = kDiv64 / 64;
  reg(u.base + kUartFbrd) = kDiv64 % 64;
  reg(u.base + kUartLcrh) = (3u << 5) | (1u << 4);  // 8 bits, FIFOs on
  reg(u.base + kUartIm) = kUartImRx;
  reg(u.base + kUartCtl) = (1u << 0) | (1u << 8) | (1u << 9);
}

template <class U>
void uart_write(U& u, const char* bytes, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) {
    while (reg(u.base + kUartFr) & kUartFrTxff) {}
    reg(u.base + kUartDr) = static_cast<std::uint8_t>(bytes[i]);
  }
}

// Moves bytes from the UART's receive FIFO into the ring until the FIFO is empty (true) or
// the ring is full (false: the rest waits in the FIFO). Run by the receive interrupt, and by
// a read that made room while the interrupt was masked (it cannot run then).
// The interrupt is cleared FIRST: a byte that lands after the last look at the FIFO then
// raises it again. Cleared after the loop, such a byte's interrupt was lost with it — and
// QEMU's PL011 raises none for the bytes that follow into a non-empty FIFO: a dead line.
template <class U>
bool uart_drain_fifo(U& u) {
  constexpr std::size_t N = U::kRingBytes;
  reg(u.base + kUartIcr) = kUartImRx;
  std::uint32_t head = u.head.load(std::memory_order_relaxed);
  const std::uint32_t tail = u.tail.load(std::memory_order_acquire);
  bool emptied = true;
  while (!(reg(u.base + kUartFr) & kUartFrRxfe)) {
    if (head - tail == N) {
      emptied = false;
      break;
    }
    u.ring[head % N] = static_cast<std::uint8_t>(reg(u.base + kUartDr));
    ++head;
  }
  u.head.store(head, std::memory_order_release);
  return emptied;
}

// A full ring masks the interrupt and leaves the bytes in the FIFO (flow control). The read
// that makes room drains the FIFO itself before it unmasks: the PL011 (QEMU's model, and a
// real one below its trigger level) raises no new receive interrupt for bytes that were
// already waiting, so unmasking alone could leave them there for ever — a dead line.
template <class U>
std::size_t uart_read(U& u, char* out, std::size_t max) {
  constexpr std::size_t N = U::kRingBytes;
  std::size_t n = 0;
  std::uint32_t tail = u.tail.load(std::memory_order_relaxed);
  const std::uint32_t head = u.head.load(std::memory_order_acquire);
  while (n < max && tail != head) {
    out[n++] = static_cast<char>(u.ring[tail % N]);
    ++tail;
  }
  u.tail.store(tail, std::memory_order_release);
  if (n > 0 && u.masked.load(std::memory_order_acquire) && uart_drain_fifo(u)) {
    u.masked.store(false, std::memory_order_relaxed);
    reg(u.base + kUartIm) = kUartImRx;
  }
  return n;
}

template <class U>
void uart_receive_interrupt(U& u) {
  if (uart_drain_fifo(u)) return;
  // Full: stop taking bytes until a read makes room.
  reg(u.base + kUartIm) = 0;
  u.masked.store(true, std::memory_order_release);
  u.stalls.store(u.stalls.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
}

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
  set_bits(kRcgc1, kRcgc1Uart0 | kRcgc1Uart1 | kRcgc1Uart2);
  set_bits(kRcgc2, kRcgc2GpioA | kRcgc2GpioD | kRcgc2GpioG);
  set_bits(kGpioA + kGpioAfsel, 0x3);        // PA0/PA1: U0Rx/U0Tx
  set_bits(kGpioA + kGpioDen, 0x3);
  set_bits(kGpioD + kGpioAfsel, 0xC);        // PD2/PD3: U1Rx/U1Tx
  set_bits(kGpioD + kGpioDen, 0xC);
  set_bits(kGpioG + kGpioAfsel, 0x3);        // PG0/PG1: U2Rx/U2Tx
  set_bits(kGpioG + kGpioDen, 0x3);
  uart_init(g_console);
  uart_init(g_can_serial);
  uart_init(g_robot_serial);
  nvic_enable(kIrqUart0);
  nvic_enable(kIrqUart1);
  nvic_enable(kIrqUart2);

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

void console_write(const char* text, std::size_t n) { uart_write(g_console, text, n); }
std::size_t console_read(char* out, std::size_t max) { return uart_read(g_console, out, max); }
std::uint32_t console_rx_stalls() { return g_console.stalls.load(std::memory_order_relaxed); }

void can_serial_write(const char* bytes, std::size_t n) { uart_write(g_can_serial, bytes, n); }
std::size_t can_serial_read(char* out, std::size_t max) { return uart_read(g_can_serial, out, max); }
std::uint32_t can_serial_rx_stalls() { return g_can_serial.stalls.load(std::memory_order_relaxed); }

void robot_serial_write(const char* bytes, std::size_t n) { uart_write(g_robot_serial, bytes, n); }
std::size_t robot_serial_read(char* out, std::size_t max) { return uart_read(g_robot_serial, out, max); }
std::uint32_t robot_serial_rx_stalls() { return g_robot_serial.stalls.load(std::memory_order_relaxed); }

std::span<const std::uint8_t> config_sector() {
  return {__config_sector, static_cast<std::size_t>(__config_sector_end - __config_sector)};
}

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

extern "C" void UART0_Handler() { rig::board::uart_receive_interrupt(rig::board::g_console); }
extern "C" void UART1_Handler() { rig::board::uart_receive_interrupt(rig::board::g_can_serial); }
extern "C" void UART2_Handler() { rig::board::uart_receive_interrupt(rig::board::g_robot_serial); }
