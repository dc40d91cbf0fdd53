// McapWriter: an MCAP file (the public MCAP format specification, major version 0), written
// in one pass to a std::ostream:
//
//   Magic Header [Chunk MessageIndex...]... DataEnd
//   Schema... Channel... Statistics ChunkIndex...      (summary section)
//   SummaryOffset...                                    (one per group above)
//   Footer Magic
//
// Every Message record sits in a Chunk (compression "": stored uncompressed, its CRC-32
// set), followed by one MessageIndex per channel in it; Schema and Channel records are
// written into the chunk that first needs them and repeated in the summary, so a viewer
// both streams the file and seeks with the chunk indexes. All CRCs are zlib's crc32.
//
// Contract: add_schema / add_channel return ids 1, 2, ... (0 is "no schema"); write()
// takes a channel id add_channel returned, log times in any order (the chunk and the
// statistics keep the earliest and latest). finish() must be called once, after the last
// write(); the file is not an MCAP file before. Nothing here is thread-safe.
// Memory: the open chunk's records and, per channel, its index entries are held until the
// chunk is closed (at chunk_bytes of records); the summary holds one index per chunk.
// Failure: a stream that stopped accepting bytes is reported by ok() and by finish().
#pragma once

#include <cstdint>
#include <map>
#include <ostream>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace rig::record {

struct McapOptions {
  std::string profile;                    // Header.profile ("" = none)
  std::string library = "rig-record";     // Header.library
  std::size_t chunk_bytes = 256 * 1024;   // [bytes] records per chunk before it is closed
};

class McapWriter {
 public:
  McapWriter(std::ostream& out, McapOptions options = {});
  std::uint16_t add_schema(std::string_view name, std::string_view encoding,
                           std::string_view data);
  std::uint16_t add_channel(std::uint16_t schema_id, std::string_view topic,
                            std::string_view message_encoding,
                            const std::map<std::string, std::string>& metadata = {});
  void write(std::uint16_t channel_id, std::uint64_t log_time_ns, std::uint64_t publish_time_ns,
             std::span<const std::uint8_t> data);
  void write(std::uint16_t channel_id, std::uint64_t log_time_ns, std::string_view data);
  bool finish();  // closes the open chunk and writes the summary, footer and magic
  bool ok() const { return out_.good(); }
  std::uint64_t message_count() const { return message_count_; }
  std::uint32_t chunk_count() const { return static_cast<std::uint32_t>(chunk_indexes_.size()); }

 private:
  struct Schema { std::uint16_t id; std::string name, encoding, data; };
  struct Channel {
    std::uint16_t id, schema_id;
    std::string topic, encoding;
    std::map<std::string, std::string> metadata;
  };
  void emit(std::span<const std::uint8_t> bytes);  // to the file; keeps the offset and CRC
  void close_chunk();
  std::uint64_t write_summary();  // returns where the summary offset section starts
  std::vector<std::uint8_t> schema_record(const Schema& s) const;
  std::vector<std::uint8_t> channel_record(const Channel& c) const;

  std::ostream& out_;
  McapOptions options_;
  std::uint64_t offset_ = 0;         // [bytes] written so far
  std::uint32_t data_crc_ = 0;       // running CRC-32 of the data section
  std::vector<Schema> schemas_;
  std::vector<Channel> channels_;
  std::vector<bool> schema_in_file_, channel_in_file_;  // by id - 1: already in a chunk
  std::vector<std::uint32_t> sequence_;                 // by channel id - 1
  std::map<std::uint16_t, std::uint64_t> channel_counts_;
  std::vector<std::uint8_t> chunk_;  // the open chunk's records
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_entries_;
  std::uint64_t chunk_start_ns_ = 0, chunk_end_ns_ = 0;
  std::uint64_t start_ns_ = 0, end_ns_ = 0, message_count_ = 0;
  std::vector<std::vector<std::uint8_t>> chunk_indexes_;  // ChunkIndex records, ready made
  bool finished_ = false;
};

// MCAP's record opcodes (the specification's table).
enum class McapOp : std::uint8_t {
  Header = 0x01, Footer = 0x02, Schema = 0x03, Channel = 0x04, Message = 0x05, Chunk = 0x06,
  MessageIndex = 0x07, ChunkIndex = 0x08, Attachment = 0x09, AttachmentIndex = 0x0A,
  Statistics = 0x0B, Metadata = 0x0C, MetadataIndex = 0x0D, SummaryOffset = 0x0E,
  DataEnd = 0x0F,
};
inline constexpr std::uint8_t kMcapMagic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};

}  // namespace rig::record
