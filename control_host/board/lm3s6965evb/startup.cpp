// Start-up of the LM3S6965: the vector table, Reset_Handler (copy .data, zero .bss, paint
// the stack, run the static constructors, main) and the handlers of the exceptions that
// end in a reset (fault, watchdog, an interrupt nobody handles), each of which first
// writes the reset record (board.cpp) so the next start can say why.
#include <cstddef>
#include <cstdint>

#include "board_internal.hpp"
#include "registers.hpp"

using namespace rig::board::lm3s6965;

extern "C" {
// From the linker script (lm3s6965evb.ld).
extern std::uint32_t __stack_top[], __stack_bottom[];
extern std::uint32_t __data_start[], __data_end[], __data_load[];
extern std::uint32_t __bss_start[], __bss_end[];
using InitFunction = void (*)();
extern InitFunction __init_array_start[], __init_array_end[];

// main(), under another name: ISO C++ does not let a program call main itself.
int rig_application_main() __asm__("main");
void Reset_Handler();
void HardFault_Handler();
void SysTick_Handler();
void UART0_Handler();
void UART1_Handler();
void UART2_Handler();
void Watchdog_Handler();
void Default_Handler();
void rig_fault_record(const std::uint32_t* frame, std::uint32_t exception);
}

namespace {

using Vector = void (*)();

// The table the core reads at reset: the initial stack pointer, then the handlers. The
// configurable faults (MemManage, BusFault, UsageFault) are left disabled, so they escalate
// to HardFault, whose handler records the cause registers of all of them.
struct VectorTable {
  const void* initial_stack;
  Vector system[15];
  Vector irq[kIrqCount];
};

constexpr VectorTable make_table() {
  VectorTable t{__stack_top, {}, {}};
  t.system[0] = Reset_Handler;
  for (int i = 1; i < 15; ++i) t.system[i] = Default_Handler;  // NMI, reserved, SVC, ...
  t.system[1] = HardFault_Handler;   // NMI: no source on this board; recorded as a fault
  t.system[2] = HardFault_Handler;
  t.system[3] = HardFault_Handler;   // MemManage
  t.system[4] = HardFault_Handler;   // BusFault
  t.system[5] = HardFault_Handler;   // UsageFault
  t.system[14] = SysTick_Handler;
  for (int i = 0; i < kIrqCount; ++i) t.irq[i] = Default_Handler;
  t.irq[kIrqUart0] = UART0_Handler;
  t.irq[kIrqUart1] = UART1_Handler;
  t.irq[kIrqUart2] = UART2_Handler;
  t.irq[kIrqWatchdog] = Watchdog_Handler;
  return t;
}

}  // namespace

__attribute__((section(".isr_vector"), used)) const VectorTable rig_vector_table = make_table();

extern "C" __attribute__((noreturn)) void Reset_Handler() {
  for (std::uint32_t *src = __data_load, *dst = __data_start; dst < __data_end;) *dst++ = *src++;
  for (std::uint32_t* p = __bss_start; p < __bss_end;) *p++ = 0;
  // Paint the stack below the current frame, so stack_peak_bytes() can find the high-water
  // mark later (64 bytes of margin for this function's own frame).
  std::uint32_t* const sp = static_cast<std::uint32_t*>(__builtin_frame_address(0));
  for (std::uint32_t* p = __stack_bottom; p + 16 < sp; ++p) *p = rig::board::kStackPaint;
  for (InitFunction* f = __init_array_start; f < __init_array_end; ++f) (*f)();
  rig_application_main();
  rig::board::system_reset();  // main never returns; if it did, start again
}

// The stacked frame (r0-r3, r12, lr, pc, xpsr) is on the main stack (the firmware never
// uses the process stack). The stack pointer is reset to the top first: a stack overflow
// faults with it below SRAM, where the C code could not run.
extern "C" __attribute__((naked)) void HardFault_Handler() {
  asm volatile(
      "mrs r0, msp\n"
      "mrs r1, ipsr\n"
      "ldr r2, =__stack_top\n"
      "mov sp, r2\n"
      "b rig_fault_record\n");
}

extern "C" __attribute__((naked)) void Watchdog_Handler() {
  asm volatile(
      "mrs r0, msp\n"
      "mrs r1, ipsr\n"
      "ldr r2, =__stack_top\n"
      "mov sp, r2\n"
      "b rig_fault_record\n");
}

extern "C" __attribute__((naked)) void Default_Handler() {
  asm volatile(
      "mrs r0, msp\n"
      "mrs r1, ipsr\n"
      "ldr r2, =__stack_top\n"
      "mov sp, r2\n"
      "b rig_fault_record\n");
}

extern "C" __attribute__((noreturn)) void rig_fault_record(const std::uint32_t* frame,
                                                          std::uint32_t exception) {
  rig::board::ResetRecord r;
  exception &= 0x1FF;
  if (exception == 3 || (exception >= 4 && exception <= 6) || exception == 2)
    r.cause = rig::board::ResetCause::HardFault;
  else if (exception == 16 + kIrqWatchdog)
    r.cause = rig::board::ResetCause::Watchdog;
  else
    r.cause = rig::board::ResetCause::UnexpectedIrq;
  r.cfsr = reg(kScbCfsr);
  r.hfsr = reg(kScbHfsr);
  r.irq = exception;
  // Read the frame only if it lies inside the stack (an overflow leaves it outside).
  const auto f = reinterpret_cast<std::uintptr_t>(frame);
  if (f >= reinterpret_cast<std::uintptr_t>(__stack_bottom) &&
      f + 8 * sizeof(std::uint32_t) <= reinterpret_cast<std::uintptr_t>(__stack_top)) {
    r.lr = frame[5];
    r.pc = frame[6];
  }
  rig::board::record_and_reset(r);
}
