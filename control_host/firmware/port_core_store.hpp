// PortCoreStore: the firmware's core memory (control_host/core_image.hpp) in the robot
// port's battery-backed RAM (PortOp::NvRead / NvWrite, hal/port_wire.hpp): it survives the
// control computer's power loss — SIGKILL of the emulator — while the robot lives, as a
// board's battery-backed SRAM survives a processor's power cut.
//
// The RAM's kPortNvBytes, this firmware's layout:
//   [0, sizeof(CoreImage))   the core image, rewritten at every action event and tick
//   [kBootRecordOffset, +12) the boot record: how many times the control host has started,
//                            which makes each incarnation's link epoch new (PROTOCOL.md:
//                            a restarted peer must come back with another epoch)
// A RAM of zeros (never written) holds no image and no boots. Portable, no heap: one
// kPortNvBytes mirror, written whole.
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "control_host/core_image.hpp"
#include "control_host/port_client.hpp"

namespace rig::firmware {

class PortCoreStore final : public control::CoreStore {
 public:
  static constexpr std::size_t kBootRecordOffset = 256;
  static_assert(sizeof(control::CoreImage) <= kBootRecordOffset, "the core image outgrew its place");
  static_assert(kBootRecordOffset + 12 <= control::kPortNvBytes);

  explicit PortCoreStore(control::PortClient& port) : port_(port) {}

  // Reads the RAM, counts this start in its boot record and writes it back. false: the
  // port failed (it is then broken).
  bool start();
  std::uint32_t boots() const { return boots_; }  // including this one (1 at the first)
  // The image the last incarnation left: nullopt when there was none (a RAM of zeros) or
  // it is damaged (*damage says how; a torn or foreign image is never half-trusted).
  std::optional<control::CoreImage> previous(util::TextLine* damage) const;

  bool write(control::CoreImage& image) override;

 private:
  struct BootRecord {
    std::uint32_t magic;
    std::uint32_t boots;
    std::uint32_t check;  // ~(magic ^ boots)
  };
  static constexpr std::uint32_t kBootMagic = 0x544F4F42;  // "BOOT"

  control::PortClient& port_;
  std::array<std::uint8_t, control::kPortNvBytes> nv_{};
  std::uint32_t boots_ = 0;
};

}  // namespace rig::firmware
