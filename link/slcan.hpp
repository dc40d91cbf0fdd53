// slcan: the Lawicel serial-line CAN protocol (the ASCII protocol of USB-CAN adapters in
// "slcan" mode, which Linux's slcan line discipline and can-utils' slcand speak), from the
// ADAPTER's side: the firmware control host is such an adapter whose bus side is its own
// link endpoint (issue 27: control_host/board/, PROTOCOL.md §16).
//
// Lines end in CR ('\r'; a '\n' is ignored, for terminals). The host sends commands:
//   Sn           bit rate n = 0..8 (10, 20, 50, 100, 125, 250, 500, 800, 1000 kbit/s); closed only
//   sxxyy        bit timing registers BTR0/BTR1 (taken as a bit rate of "custom"); closed only
//   O / L / C    open / open listen-only / close the channel
//   tIIILDD..    transmit a standard frame (3 hex digits of id, DLC 0..8, 2 hex digits a byte)
//   TIIIIIIIILDD.. an extended one (8 hex digits of id, 29 bits); rIIIL, RIIIIIIIIL: remote
//   F V N        status flags, version, serial number
//   Z0 / Z1      timestamps off / on (on is refused: this adapter sends none)
//   Mxxxxxxxx mxxxxxxxx  acceptance code / mask: only "accept all" (M00000000, mFFFFFFFF)
// and gets CR for a command done, BEL ('\a') for one refused (malformed, unknown, or not
// allowed in this state); a transmit is answered "z\r" (standard) or "Z\r" (extended). The
// adapter sends the frames it receives from the bus as the same t/T/r/R lines, while open.
//
// Memory: fixed (one line buffer of kSlcanLineCapacity); no allocation. Single thread.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

#include "link/can_frame.hpp"

namespace rig::link {

// The longest line either side sends: 'T', 8 id digits, the DLC, 16 data digits, CR.
constexpr std::size_t kSlcanMaxLine = 1 + 8 + 1 + 2 * kClassicMaxLen + 1;  // 27 [bytes]
// A received line is kept up to this many bytes before its CR (longer: refused whole).
constexpr std::size_t kSlcanLineCapacity = kSlcanMaxLine;

// Writes `f` as its slcan line, CR included, into `out`; returns its length, or 0 when no
// slcan line can carry it (a CAN FD frame, an error frame, more than 8 bytes, an id out of
// its range). O(len).
std::size_t slcan_format(const CanFrame& f, std::span<char, kSlcanMaxLine> out);

// Parses a t/T/r/R line (without its CR) into `out`. Returns nullptr, or what is wrong
// with the line (a static string). O(len).
const char* slcan_parse_frame(std::string_view line, CanFrame& out);

// What the adapter's bus side is: where the frames the host transmits go, and where its
// answers go (the serial line back to the host).
class SlcanPeer {
 public:
  virtual ~SlcanPeer() = default;
  virtual void slcan_reply(std::string_view bytes) = 0;
  virtual void slcan_transmit(const CanFrame& frame) = 0;
};

struct SlcanCounters {
  std::uint32_t lines = 0;         // lines taken (CR seen), empty ones not counted
  std::uint32_t frames = 0;        // transmit commands passed to the bus side
  std::uint32_t refused = 0;       // lines answered with BEL
  std::uint32_t overlong = 0;      // of those: longer than kSlcanLineCapacity
};

class SlcanAdapter {
 public:
  // Takes bytes from the host; answers through peer.slcan_reply, and gives transmitted
  // frames to peer.slcan_transmit (only while open, not listen-only). O(bytes).
  void feed(std::span<const char> bytes, SlcanPeer& peer);
  bool open() const { return open_; }
  bool listen_only() const { return listen_only_; }
  // 0..8 after an S command (the index of the bit rate), -1 before, -2 after an s command.
  int bitrate_index() const { return bitrate_index_; }
  const SlcanCounters& counters() const { return counters_; }
  // The bit rate [bit/s] of an S index 0..8; 0 for any other.
  static std::uint32_t bitrate_of_index(int index);

 private:
  void take_line(std::string_view line, SlcanPeer& peer);
  void refuse(SlcanPeer& peer);

  char line_[kSlcanLineCapacity]{};
  std::size_t line_len_ = 0;
  bool overflowed_ = false;  // the current line ran past the buffer: refused at its CR
  bool open_ = false;
  bool listen_only_ = false;
  int bitrate_index_ = -1;
  SlcanCounters counters_;
};

}  // namespace rig::link
