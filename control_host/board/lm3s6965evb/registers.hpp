// The LM3S6965's registers this board support uses (Stellaris LM3S6965 datasheet; the
// Cortex-M3 system registers from the ARMv7-M Architecture Reference Manual). Only this
// folder includes it.
#pragma once

#include <cstdint>

namespace rig::board::lm3s6965 {

inline volatile std::uint32_t& reg(std::uint32_t address) {
  return *reinterpret_cast<volatile std::uint32_t*>(address);
}

// System control.
constexpr std::uint32_t kSysctl = 0x400FE000;
constexpr std::uint32_t kRcgc0 = kSysctl + 0x100;  // run-mode clock gating 0: bit 3 watchdog
constexpr std::uint32_t kRcgc1 = kSysctl + 0x104;  // bit 0 UART0
constexpr std::uint32_t kRcgc2 = kSysctl + 0x108;  // bit 0 GPIO port A
constexpr std::uint32_t kRcgc0Wdt = 1u << 3;
constexpr std::uint32_t kRcgc1Uart0 = 1u << 0;
constexpr std::uint32_t kRcgc2GpioA = 1u << 0;
// Core clock after reset: QEMU's model derives it from RCC's reset value (SYSDIV field
// 0xF: 200 MHz / 16); a real board would set up the PLL first and change this constant.
constexpr std::uint32_t kCoreClockHz = 12'500'000;

// GPIO port A: PA0 = U0Rx, PA1 = U0Tx as their alternate function.
constexpr std::uint32_t kGpioA = 0x40004000;
constexpr std::uint32_t kGpioAfsel = 0x420;  // offsets from a port's base
constexpr std::uint32_t kGpioDen = 0x51C;

// UART0 (console), UART1 (the CAN channel's slcan line), UART2 (the robot): PL011s. Each
// register is its UART's base + the offset.
constexpr std::uint32_t kUart0 = 0x4000C000;
constexpr std::uint32_t kUart1 = 0x4000D000;
constexpr std::uint32_t kUart2 = 0x4000E000;  // the robot's port (hal/port_wire.hpp framing)
constexpr std::uint32_t kUartDr = 0x000;
constexpr std::uint32_t kUartFr = 0x018;    // flags: bit 4 RXFE, bit 5 TXFF
constexpr std::uint32_t kUartIbrd = 0x024;
constexpr std::uint32_t kUartFbrd = 0x028;
constexpr std::uint32_t kUartLcrh = 0x02C;  // bits 5-6 WLEN (3: 8 bits), bit 4 FEN
constexpr std::uint32_t kUartCtl = 0x030;   // bit 0 UARTEN, bit 8 TXE, bit 9 RXE
constexpr std::uint32_t kUartIm = 0x038;    // bit 4 RXIM, bit 6 RTIM
constexpr std::uint32_t kUartMis = 0x040;
constexpr std::uint32_t kUartIcr = 0x044;
constexpr std::uint32_t kUartFrRxfe = 1u << 4;
constexpr std::uint32_t kUartFrTxff = 1u << 5;
constexpr std::uint32_t kUartImRx = (1u << 4) | (1u << 6);
constexpr int kIrqUart0 = 5;
constexpr int kIrqUart1 = 6;
constexpr int kIrqUart2 = 33;
// UART1's pins: PD2 = U1Rx, PD3 = U1Tx (alternate function of GPIO port D).
constexpr std::uint32_t kRcgc1Uart1 = 1u << 1;
constexpr std::uint32_t kRcgc2GpioD = 1u << 3;
constexpr std::uint32_t kGpioD = 0x40007000;
// UART2's pins: PG0 = U2Rx, PG1 = U2Tx (alternate function of GPIO port G).
constexpr std::uint32_t kRcgc1Uart2 = 1u << 2;
constexpr std::uint32_t kRcgc2GpioG = 1u << 6;
constexpr std::uint32_t kGpioG = 0x40026000;

// Watchdog timer 0: counts the core clock down from LOAD; the first time-out raises its
// interrupt, the second (with RESEN) resets the chip.
constexpr std::uint32_t kWdt = 0x40000000;
constexpr std::uint32_t kWdtLoad = kWdt + 0x000;
constexpr std::uint32_t kWdtCtl = kWdt + 0x008;      // bit 0 INTEN, bit 1 RESEN
constexpr std::uint32_t kWdtIcr = kWdt + 0x00C;      // any write: clear and reload
constexpr std::uint32_t kWdtLock = kWdt + 0xC00;
constexpr std::uint32_t kWdtUnlockKey = 0x1ACCE551;
constexpr int kIrqWatchdog = 18;

// Cortex-M3 system control space.
constexpr std::uint32_t kSysTickCtrl = 0xE000E010;   // bit 0 ENABLE, 1 TICKINT, 2 CLKSOURCE
constexpr std::uint32_t kSysTickLoad = 0xE000E014;
constexpr std::uint32_t kSysTickVal = 0xE000E018;
constexpr std::uint32_t kScbIcsr = 0xE000ED04;       // bit 26 PENDSTSET: SysTick pending
constexpr std::uint32_t kIcsrPendStSet = 1u << 26;
constexpr std::uint32_t kNvicIser0 = 0xE000E100;
constexpr std::uint32_t kScbAircr = 0xE000ED0C;
constexpr std::uint32_t kAircrSysResetReq = 0x05FA0004;  // VECTKEY | SYSRESETREQ
constexpr std::uint32_t kScbShcsr = 0xE000ED24;
constexpr std::uint32_t kScbCfsr = 0xE000ED28;
constexpr std::uint32_t kScbHfsr = 0xE000ED2C;

// Interrupt lines of the LM3S6965 (its vector table has 16 system entries and these).
constexpr int kIrqCount = 48;

}  // namespace rig::board::lm3s6965
