#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>

#include "control_host/core_memory.hpp"

namespace rig::control {
namespace {

std::string temp_path(const char* name) {
  const auto p = std::filesystem::temp_directory_path() / name;
  std::filesystem::remove(p);
  return p.string();
}

TEST(CoreMemory, ImageSurvivesTheProcess) {
  const std::string path = temp_path("rig_core_roundtrip.core");
  CoreImage image;
  image.dp_x = 3;
  image.dp_y = 9;
  image.heading = static_cast<std::uint8_t>(route::Dir::E);
  image.distance_since_dp_m = 1.25;
  image.running = 1;
  image.last_started_id = 37;
  image.report_count = 1;
  image.reports[0].action_id = 36;
  {
    CoreMemory core;
    std::optional<CoreImage> previous;
    ASSERT_FALSE(core.open(path, &previous));
    EXPECT_FALSE(previous) << "a new file is a fresh core";
    ASSERT_TRUE(core.write(image));
    image.distance_since_dp_m = 1.5;  // rewritten in place, every tick
    ASSERT_TRUE(core.write(image));
  }
  CoreMemory again;
  std::optional<CoreImage> previous;
  ASSERT_FALSE(again.open(path, &previous));
  ASSERT_TRUE(previous);
  EXPECT_EQ(previous->writes, 2u);
  EXPECT_EQ(previous->dp_x, 3);
  EXPECT_EQ(previous->last_started_id, 37);
  EXPECT_DOUBLE_EQ(previous->distance_since_dp_m, 1.5);
  EXPECT_EQ(previous->reports[0].action_id, 36);
  EXPECT_EQ(std::filesystem::file_size(path), sizeof(CoreImage));
  std::filesystem::remove(path);
}

TEST(CoreMemory, DamagedOrForeignFilesAreRefusedWithTheirName) {
  const std::string path = temp_path("rig_core_damaged.core");
  {
    CoreMemory core;
    CoreImage image;
    ASSERT_FALSE(core.open(path, nullptr));
    ASSERT_TRUE(core.write(image));
  }
  {  // flip one byte inside the image
    std::FILE* f = std::fopen(path.c_str(), "r+b");
    std::fseek(f, 20, SEEK_SET);
    std::fputc(0x5a, f);
    std::fclose(f);
  }
  CoreMemory core;
  std::optional<CoreImage> previous;
  auto err = core.open(path, &previous);
  ASSERT_TRUE(err);
  EXPECT_NE(err->find(path), std::string::npos) << *err;
  EXPECT_NE(err->find("checksum"), std::string::npos) << *err;
  EXPECT_FALSE(previous);
  {
    std::FILE* f = std::fopen(path.c_str(), "wb");
    std::fputs("not a core image", f);
    std::fclose(f);
  }
  CoreMemory other;
  err = other.open(path, &previous);
  ASSERT_TRUE(err);
  EXPECT_NE(err->find("bytes"), std::string::npos) << *err;
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace rig::control
