#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <functional>
#include <limits>

#include "control_host/core_memory.hpp"
#include "control_host/link_action_source.hpp"
#include "link/inproc_bus.hpp"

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
  image.have_started = 1;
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

// A checksummed image that a running control host could have written: the baseline the
// mutations below break one field at a time.
CoreImage sane_image() {
  CoreImage image;
  image.dp_x = 3;
  image.dp_y = 9;
  image.heading = static_cast<std::uint8_t>(route::Dir::W);
  image.have_started = 1;
  image.running = 1;
  image.last_started_id = 70;
  image.running_from_x = 6;
  image.running_from_y = 9;
  image.distance_since_dp_m = -1.0;
  image.pos_x_cells = 5.0;
  image.pos_y_cells = 9.0;
  image.odo_x_cells = 5.0;
  image.odo_y_cells = 9.0;
  image.odo_theta_rad = 3.14159;
  image.report_count = 1;
  image.reports[0].action_id = 69;
  return image;
}

// Fuzz finding: open() checked magic, version, size and checksum, and restore() then used
// every field as it was (a NaN or negative distance cast to uint16_t, an extreme dp_x
// overflowing int). Every field is now checked; a bad one rejects the whole image and the
// host starts afresh, as with no core.
TEST(CoreMemory, AFieldOutOfRangeRejectsTheWholeImage) {
  const std::string path = temp_path("rig_core_fields.core");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const struct {
    const char* field;
    std::function<void(CoreImage&)> spoil;
  } cases[] = {
      {"dp_x", [](CoreImage& m) { m.dp_x = std::numeric_limits<std::int32_t>::max(); }},
      {"dp_y", [](CoreImage& m) { m.dp_y = -1; }},
      {"heading", [](CoreImage& m) { m.heading = 4; }},
      {"have_started", [](CoreImage& m) { m.have_started = 2; }},
      {"running", [](CoreImage& m) { m.have_started = 0; }},
      {"running_action", [](CoreImage& m) { m.running_action = 5; }},
      {"last_started_id", [](CoreImage& m) { m.last_started_id = 2048; }},
      {"flags", [](CoreImage& m) { m.flags = 2; }},
      {"running_from_x", [](CoreImage& m) { m.running_from_x = 65536; }},
      {"distance_since_dp_m", [&](CoreImage& m) { m.distance_since_dp_m = nan; }},
      {"distance_since_dp_m", [&](CoreImage& m) { m.distance_since_dp_m = -inf; }},
      {"distance_since_dp_m", [](CoreImage& m) { m.distance_since_dp_m = -1e6; }},
      {"pos_x_cells", [&](CoreImage& m) { m.pos_x_cells = inf; }},
      {"pos_y_cells", [](CoreImage& m) { m.pos_y_cells = -2.0; }},
      {"odo_x_cells", [&](CoreImage& m) { m.odo_x_cells = nan; }},
      {"odo_theta_rad", [](CoreImage& m) { m.odo_theta_rad = 7.0; }},
      {"report_count", [](CoreImage& m) { m.report_count = 17; }},
      {"reports[0]", [](CoreImage& m) { m.reports[0].reason = static_cast<route::FailReason>(8); }},
      {"reports[0]", [](CoreImage& m) { m.reports[0].displacement_cm = 20000; }},
  };
  {
    CoreImage good = sane_image();
    EXPECT_FALSE(core_image_problem(good)) << core_image_problem(good)->view();
  }
  for (const auto& c : cases) {
    SCOPED_TRACE(c.field);
    CoreImage image = sane_image();
    c.spoil(image);
    {
      CoreMemory core;
      ASSERT_FALSE(core.open(path, nullptr));
      ASSERT_TRUE(core.write(image));  // a valid checksum over bad contents
    }
    CoreMemory again;
    std::optional<CoreImage> previous;
    std::string rejected;
    EXPECT_FALSE(again.open(path, &previous, &rejected)) << "not fatal: the host starts afresh";
    EXPECT_FALSE(previous);
    EXPECT_NE(rejected.find(path), std::string::npos) << rejected;
    EXPECT_NE(rejected.find(c.field), std::string::npos) << rejected;
    ASSERT_TRUE(again.write(image = CoreImage{}));  // the fresh incarnation's first write
    std::filesystem::remove(path);
  }
}

route::RouteMap etl_map() {
  auto r = route::RouteMap::load(std::string(RIG_MAPS_DIR) + "/etl1975.map");
  return std::get<route::RouteMap>(std::move(r));
}

// restore() checks the image itself (it is public) and against its map.
TEST(LinkActionSourceRestore, RejectsAnImageOffItsMapOrOutOfRange) {
  const route::RouteMap map = etl_map();
  LinkActionSource source(map, nullptr);
  EXPECT_EQ(source.restore(sane_image()), RestoreResult::ResumedInterrupted);
  CoreImage off = sane_image();
  off.dp_x = 60000;  // on the wire, not on this map
  LinkActionSource a(map, nullptr);
  EXPECT_EQ(a.restore(off), RestoreResult::Rejected);
  ASSERT_TRUE(a.restore_problem(off));
  EXPECT_NE(a.restore_problem(off)->view().find("off the"), std::string::npos) << a.restore_problem(off)->view();
  CoreImage nan_distance = sane_image();
  nan_distance.distance_since_dp_m = std::numeric_limits<double>::quiet_NaN();
  LinkActionSource b(map, nullptr);
  EXPECT_EQ(b.restore(nan_distance), RestoreResult::Rejected);
}

// Fuzz finding: pump() stopped at a message the session refused as invalid and never
// removed it, so everything behind it waited for good. Now it is dropped and counted.
TEST(LinkActionSourcePump, AnInvalidMessageIsDroppedNotWedged) {
  const route::RouteMap map = etl_map();
  link::InprocBus bus(1, {});
  link::FrameTransport& port = bus.add_port();
  LinkActionSource source(map, nullptr);
  // An endpoint in the planner's role: every Up message this source sends is refused as
  // Invalid (wrong direction), a refusal that can never clear.
  link::LinkConfig c;
  c.role = link::Role::Planner;
  c.local_epoch = 5;
  link::LinkEndpoint wrong(port, source, c);
  source.attach(wrong);
  route::ExecReport ok;
  ok.last_decision_point = {3, 9};
  source.on_action_finished(1, ok);
  source.on_action_finished(2, ok);
  source.pump(1000);
  EXPECT_EQ(source.stats().unsendable, 2u) << "each refused message dropped once";
  source.pump(2000);
  EXPECT_EQ(source.stats().unsendable, 2u) << "and not retried";
}

}  // namespace
}  // namespace rig::control
