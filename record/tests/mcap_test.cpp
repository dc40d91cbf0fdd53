// The writer's output read back by the reader, and the reader's checks shown to fail on
// files with one thing wrong (each mutation below breaks one rule the reader states).
#include <gtest/gtest.h>

#include <sstream>

#include "record/mcap_bytes.hpp"
#include "record/mcap_reader.hpp"
#include "record/mcap_writer.hpp"

namespace rig::record {
namespace {

std::vector<std::uint8_t> bytes_of(const std::string& s) { return {s.begin(), s.end()}; }

// Two channels over one schema, 300 messages of 1 KiB in chunks of 8 KiB: several chunks.
std::string sample_file(std::size_t chunk_bytes = 8 * 1024) {
  std::ostringstream out;
  McapWriter w(out, {"", "test", chunk_bytes});
  const auto schema = w.add_schema("rig.Test", "jsonschema", R"({"type":"object"})");
  const auto a = w.add_channel(schema, "/a", "json", {{"k", "v"}});
  const auto b = w.add_channel(schema, "/b", "json");
  for (int i = 0; i < 300; ++i)
    w.write(i % 3 == 0 ? b : a, 1000 + 10 * static_cast<std::uint64_t>(i), std::string(1024, 'a' + i % 26));
  EXPECT_TRUE(w.finish());
  return out.str();
}

TEST(Mcap, WhatIsWrittenReadsBackMessageForMessage) {
  const auto file = bytes_of(sample_file());
  std::string error;
  const auto m = read_mcap(file, &error);
  ASSERT_TRUE(m) << error;
  EXPECT_EQ(m->library, "test");
  ASSERT_EQ(m->schemas.size(), 1u);
  EXPECT_EQ(m->schemas[0].name, "rig.Test");
  ASSERT_EQ(m->channels.size(), 2u);
  // In the order the file first has them: /b carries the first message.
  EXPECT_EQ(m->channels[0].topic, "/b");
  EXPECT_EQ(m->channels[1].topic, "/a");
  EXPECT_EQ(m->channels[1].metadata.at("k"), "v");
  ASSERT_EQ(m->messages.size(), 300u);
  EXPECT_GT(m->chunk_count, 30u);  // 300 KiB in 8 KiB chunks
  for (int i = 0; i < 300; ++i) {
    EXPECT_EQ(m->messages[i].log_time_ns, 1000u + 10 * i);
    EXPECT_EQ(m->messages[i].channel_id, i % 3 == 0 ? 2 : 1);
    EXPECT_EQ(m->messages[i].data, bytes_of(std::string(1024, 'a' + i % 26)));
  }
  // Sequence numbers count per channel.
  EXPECT_EQ(m->messages[3].sequence, 1u);
  EXPECT_EQ(m->messages[4].sequence, 2u);
}

TEST(Mcap, StartsAndEndsWithTheMagicAndAHeader) {
  const auto file = sample_file();
  const std::string magic("\x89MCAP0\r\n", 8);
  EXPECT_EQ(file.substr(0, 8), magic);
  EXPECT_EQ(file.substr(file.size() - 8), magic);
  EXPECT_EQ(file[8], 0x01);  // Header opcode
}

TEST(Mcap, EmptyFileIsValid) {
  std::ostringstream out;
  McapWriter w(out);
  ASSERT_TRUE(w.finish());
  std::string error;
  const auto m = read_mcap(bytes_of(out.str()), &error);
  ASSERT_TRUE(m) << error;
  EXPECT_TRUE(m->messages.empty());
  EXPECT_EQ(m->chunk_count, 0u);
}

// Flipping one byte anywhere is caught: by a CRC, a length, an offset or an index.
TEST(Mcap, EveryFlippedByteIsCaught) {
  const auto good = bytes_of(sample_file(64 * 1024));
  std::size_t caught = 0, tried = 0;
  for (std::size_t at = 0; at < good.size(); at += 97) {
    auto bad = good;
    bad[at] ^= 0x5A;
    std::string error;
    ++tried;
    if (!read_mcap(bad, &error)) ++caught;
    else ADD_FAILURE() << "a flipped byte at offset " << at << " was not caught";
  }
  EXPECT_EQ(caught, tried);
}

TEST(Mcap, ATruncatedFileNamesWhereItEnds) {
  const auto good = bytes_of(sample_file());
  const std::vector<std::uint8_t> cut(good.begin(), good.begin() + good.size() / 2);
  std::string error;
  EXPECT_FALSE(read_mcap(cut, &error));
  EXPECT_NE(error.find("offset"), std::string::npos) << error;
}

TEST(Mcap, UnknownChannelIsAnError) {
  std::ostringstream out;
  McapWriter w(out);
  EXPECT_THROW(w.write(1, 0, "x"), std::invalid_argument);
  EXPECT_THROW(w.add_channel(3, "/x", "json"), std::invalid_argument);
}

// Zlib's CRC-32 of "123456789" is the check value of the CRC-32 MCAP names.
TEST(Mcap, CrcIsTheStandardCrc32) {
  const std::string s = "123456789";
  EXPECT_EQ(crc32_of(bytes_of(s)), 0xCBF43926u);
}

}  // namespace
}  // namespace rig::record
