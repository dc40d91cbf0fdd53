#include "control_host/core_memory.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace rig::control {

CoreMemory::~CoreMemory() {
  if (fd_ >= 0) ::close(fd_);
}

std::optional<std::string> CoreMemory::open(const std::string& path,
                                            std::optional<CoreImage>* previous,
                                            std::string* rejected) {
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) return path + ": cannot open core memory file: " + std::strerror(errno);
  struct stat st {};
  ::fstat(fd_, &st);
  if (previous) previous->reset();
  if (rejected) rejected->clear();
  if (st.st_size == 0) return std::nullopt;  // a fresh core
  CoreImage image;
  if (st.st_size != static_cast<off_t>(sizeof image) ||
      ::pread(fd_, &image, sizeof image, 0) != static_cast<ssize_t>(sizeof image))
    return path + ": not a core memory image of this version (" + std::to_string(st.st_size) +
           " bytes, want " + std::to_string(sizeof image) + "); delete it to start afresh";
  if (auto damage = core_image_damage(image))
    return path + ": core memory image is damaged or foreign (" + std::string(damage->view()) + ")";
  if (auto problem = core_image_problem(image)) {
    if (rejected) *rejected = path + ": core memory image rejected: " + std::string(problem->view()) + "; starting afresh";
    return std::nullopt;
  }
  if (previous) *previous = image;
  return std::nullopt;
}

bool CoreMemory::write(CoreImage& image) {
  if (fd_ < 0) return false;
  core_stamp(image);
  return ::pwrite(fd_, &image, sizeof image, 0) == static_cast<ssize_t>(sizeof image);
}

}  // namespace rig::control
