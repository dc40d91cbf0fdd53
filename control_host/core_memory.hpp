// CoreMemory: the control host's CoreStore (core_image.hpp) on Linux — the CoreImage in a
// small file, rewritten in place at every action event and every tick, and read back by a
// control host started with the same --core file after it was killed.
//
// Contract: write() is one pwrite of sizeof(CoreImage) bytes at offset 0 — no allocation,
// no fsync (a killed process loses nothing the kernel has; a power cut may lose the last
// ticks). open() refuses an image whose magic, version, size or checksum is wrong, so a
// torn or foreign file is reported, never half-trusted; an image with a field out of range
// is rejected (core_image_problem) and the host starts fresh.
#pragma once

#include <optional>
#include <string>

#include "control_host/core_image.hpp"

namespace rig::control {

class CoreMemory final : public CoreStore {
 public:
  CoreMemory() = default;
  ~CoreMemory();
  CoreMemory(const CoreMemory&) = delete;
  CoreMemory& operator=(const CoreMemory&) = delete;

  // Opens (creating) `path`. If it holds a valid image, *previous receives it. Returns an
  // error message ("path: ...") when the file cannot be opened or holds something else.
  // An image with a field out of range is not an error: *previous stays empty, *rejected
  // (if given) says which field ("path: core memory image rejected: ..."), and the caller
  // starts fresh; its first write() replaces the image.
  std::optional<std::string> open(const std::string& path, std::optional<CoreImage>* previous,
                                  std::string* rejected = nullptr);
  // Stamps writes and checksum, then writes. false when the write failed.
  bool write(CoreImage& image) override;
  bool is_open() const { return fd_ >= 0; }

 private:
  int fd_ = -1;
};

}  // namespace rig::control
