#include "control_host/core_memory.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstddef>
#include <cstring>

namespace rig::control {

std::uint32_t core_checksum(const CoreImage& image) {
  const auto* p = reinterpret_cast<const unsigned char*>(&image);
  std::uint32_t h = 2166136261u;
  for (std::size_t i = 0; i < offsetof(CoreImage, checksum); ++i) h = (h ^ p[i]) * 16777619u;
  return h;
}

CoreMemory::~CoreMemory() {
  if (fd_ >= 0) ::close(fd_);
}

std::optional<std::string> CoreMemory::open(const std::string& path,
                                            std::optional<CoreImage>* previous) {
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) return path + ": cannot open core memory file: " + std::strerror(errno);
  struct stat st {};
  ::fstat(fd_, &st);
  if (previous) previous->reset();
  if (st.st_size == 0) return std::nullopt;  // a fresh core
  CoreImage image;
  if (st.st_size != static_cast<off_t>(sizeof image) ||
      ::pread(fd_, &image, sizeof image, 0) != static_cast<ssize_t>(sizeof image))
    return path + ": not a core memory image of this version (" + std::to_string(st.st_size) +
           " bytes, want " + std::to_string(sizeof image) + "); delete it to start afresh";
  if (image.magic != CoreImage::kMagic || image.version != CoreImage::kVersion ||
      image.size != sizeof image || image.checksum != core_checksum(image))
    return path + ": core memory image is damaged or foreign (bad magic, version or checksum)";
  if (previous) *previous = image;
  return std::nullopt;
}

bool CoreMemory::write(CoreImage& image) {
  if (fd_ < 0) return false;
  ++image.writes;
  image.checksum = core_checksum(image);
  return ::pwrite(fd_, &image, sizeof image, 0) == static_cast<ssize_t>(sizeof image);
}

}  // namespace rig::control
