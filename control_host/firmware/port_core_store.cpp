#include "control_host/firmware/port_core_store.hpp"

#include <cstring>

namespace rig::firmware {

bool PortCoreStore::start() {
  if (!port_.nv_read(nv_)) return false;
  BootRecord r;
  std::memcpy(&r, nv_.data() + kBootRecordOffset, sizeof r);
  const bool valid = r.magic == kBootMagic && r.check == ~(r.magic ^ r.boots);
  boots_ = (valid ? r.boots : 0) + 1;
  r = {kBootMagic, boots_, ~(kBootMagic ^ boots_)};
  std::memcpy(nv_.data() + kBootRecordOffset, &r, sizeof r);
  return port_.nv_write(0, nv_);
}

std::optional<control::CoreImage> PortCoreStore::previous(util::TextLine* damage) const {
  control::CoreImage image;
  std::memcpy(&image, nv_.data(), sizeof image);
  if (image.magic == 0) return std::nullopt;  // never written
  if (auto why = control::core_image_damage(image)) {
    if (damage) *damage = *why;
    return std::nullopt;
  }
  return image;
}

bool PortCoreStore::write(control::CoreImage& image) {
  control::core_stamp(image);
  std::memcpy(nv_.data(), &image, sizeof image);
  return port_.nv_write(0, std::span(nv_).first(sizeof image));  // every tick: only the image
}

}  // namespace rig::firmware
