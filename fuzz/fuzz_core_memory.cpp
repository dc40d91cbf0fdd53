// fuzz_core_memory: the control host's core-memory image as a restarted control host
// reads it — CoreMemory::open on a file holding the input, then LinkActionSource::restore
// of what it accepted and the first LinkUp (which resends the image's reports).
// With the first input byte odd, the harness stamps a valid magic, version, size and
// checksum, so the fuzzer reaches restore() with arbitrary fields.
// Oracle: open() accepts only an image whose checksum matches; restore() and the resend
// lose nothing (LinkSourceStats::outbox_full stays 0) and queue at most kLinkUpBurst.
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <string>

#include "control_host/core_memory.hpp"
#include "control_host/link_action_source.hpp"
#include "fuzz/fuzz_input.hpp"

using namespace rig;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const bool stamp = data[0] & 1;
  std::string bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
  if (stamp) {
    control::CoreImage image;
    std::memcpy(&image, bytes.data(), std::min(bytes.size(), sizeof image));
    image.magic = control::CoreImage::kMagic;
    image.version = control::CoreImage::kVersion;
    image.size = sizeof image;
    image.checksum = control::core_checksum(image);
    bytes.assign(reinterpret_cast<const char*>(&image), sizeof image);
  }
  const std::string path = "/tmp/rig_fuzz_core_" + std::to_string(::getpid()) + ".core";
  if (std::FILE* f = std::fopen(path.c_str(), "wb")) {
    std::fwrite(bytes.data(), 1, bytes.size(), f);
    std::fclose(f);
  }
  std::optional<control::CoreImage> previous;
  control::CoreMemory core;
  const auto err = core.open(path, &previous);
  std::remove(path.c_str());
  if (err) {
    RIG_FUZZ_CHECK(!previous && err->rfind(path, 0) == 0);
    return 0;
  }
  if (!previous) return 0;  // an empty file: a fresh core
  RIG_FUZZ_CHECK(previous->checksum == control::core_checksum(*previous));

  static const route::RouteMap map = [] {
    auto m = route::RouteMap::load(RIG_MAPS_DIR "/etl1975.map");
    return std::get<route::RouteMap>(m);
  }();
  control::LinkActionSource source(map, nullptr);
  control::CoreImage live{};
  source.attach_core(core, live);
  (void)source.restore(*previous);
  source.on_link_event({link::LinkEvent::Kind::LinkUp, 100, 0});
  RIG_FUZZ_CHECK(source.stats().outbox_full == 0);
  RIG_FUZZ_CHECK(source.stats().reports_resent <= control::LinkActionSource::kReportRing);
  return 0;
}
