// read_mcap: reads back and checks an MCAP file as McapWriter writes it (uncompressed
// chunks), for the tests and the fuzz target: not a general MCAP library. It checks what
// a viewer relies on: both magics, Header first, every record's length within its
// section, each chunk's CRC-32 and sizes, that every MessageIndex entry names a Message of
// its channel at its log time in the chunk before it, the DataEnd CRC, the summary's
// schemas and channels equal to the data section's, the Statistics counts, each
// ChunkIndex pointing at its chunk and its message indexes, each SummaryOffset at a group
// of its opcode, and the footer's offsets and CRC.
//
// Failure: nullopt, and *error = "offset N: what" (N the byte offset in the file).
// Memory: copies every schema, channel and message; the whole file is in memory anyway.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace rig::record {

struct McapSchemaInfo {
  std::uint16_t id = 0;
  std::string name, encoding, data;
  friend bool operator==(const McapSchemaInfo&, const McapSchemaInfo&) = default;
};
struct McapChannelInfo {
  std::uint16_t id = 0, schema_id = 0;
  std::string topic, message_encoding;
  std::map<std::string, std::string> metadata;
  friend bool operator==(const McapChannelInfo&, const McapChannelInfo&) = default;
};
struct McapMessage {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time_ns = 0, publish_time_ns = 0;
  std::vector<std::uint8_t> data;
};
struct McapContents {
  std::string profile, library;
  std::vector<McapSchemaInfo> schemas;    // in the order they appear
  std::vector<McapChannelInfo> channels;
  std::vector<McapMessage> messages;      // in file order
  std::uint32_t chunk_count = 0;
};

std::optional<McapContents> read_mcap(std::span<const std::uint8_t> file, std::string* error);

}  // namespace rig::record
