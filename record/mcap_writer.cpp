#include "record/mcap_writer.hpp"

#include <algorithm>
#include <stdexcept>

#include "record/mcap_bytes.hpp"

namespace rig::record {

namespace {

constexpr std::uint8_t op(McapOp o) { return static_cast<std::uint8_t>(o); }

// Each summary group's opcode with its [start, end) in the file, for the SummaryOffsets.
struct Group { McapOp opcode; std::uint64_t start, end; };

}  // namespace

McapWriter::McapWriter(std::ostream& out, McapOptions options)
    : out_(out), options_(std::move(options)) {
  emit(kMcapMagic);
  Bytes header;
  header.str(options_.profile);
  header.str(options_.library);
  emit(mcap_record(op(McapOp::Header), header));
}

void McapWriter::emit(std::span<const std::uint8_t> bytes) {
  out_.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  data_crc_ = crc32_of(bytes, data_crc_);
  offset_ += bytes.size();
}

std::vector<std::uint8_t> McapWriter::schema_record(const Schema& s) const {
  Bytes b;
  b.u16(s.id);
  b.str(s.name);
  b.str(s.encoding);
  b.bytes32(s.data);
  return mcap_record(op(McapOp::Schema), b);
}

std::vector<std::uint8_t> McapWriter::channel_record(const Channel& c) const {
  Bytes b;
  b.u16(c.id);
  b.u16(c.schema_id);
  b.str(c.topic);
  b.str(c.encoding);
  Bytes entries;
  for (const auto& [key, value] : c.metadata) { entries.str(key); entries.str(value); }
  b.u32(static_cast<std::uint32_t>(entries.v.size()));
  b.raw(entries.v);
  return mcap_record(op(McapOp::Channel), b);
}

std::uint16_t McapWriter::add_schema(std::string_view name, std::string_view encoding,
                                     std::string_view data) {
  if (schemas_.size() >= 0xFFFF) throw std::length_error("McapWriter: more than 65535 schemas");
  const auto id = static_cast<std::uint16_t>(schemas_.size() + 1);
  schemas_.push_back({id, std::string(name), std::string(encoding), std::string(data)});
  schema_in_file_.push_back(false);
  return id;
}

std::uint16_t McapWriter::add_channel(std::uint16_t schema_id, std::string_view topic,
                                      std::string_view message_encoding,
                                      const std::map<std::string, std::string>& metadata) {
  if (schema_id > schemas_.size()) throw std::invalid_argument("McapWriter::add_channel: unknown schema id");
  if (channels_.size() >= 0xFFFF) throw std::length_error("McapWriter: more than 65535 channels");
  const auto id = static_cast<std::uint16_t>(channels_.size() + 1);
  channels_.push_back({id, schema_id, std::string(topic), std::string(message_encoding), metadata});
  channel_in_file_.push_back(false);
  sequence_.push_back(0);
  channel_counts_[id] = 0;
  return id;
}

void McapWriter::write(std::uint16_t channel_id, std::uint64_t log_time_ns,
                       std::string_view data) {
  write(channel_id, log_time_ns, log_time_ns,
        {reinterpret_cast<const std::uint8_t*>(data.data()), data.size()});
}

void McapWriter::write(std::uint16_t channel_id, std::uint64_t log_time_ns,
                       std::uint64_t publish_time_ns, std::span<const std::uint8_t> data) {
  if (finished_) throw std::logic_error("McapWriter::write after finish()");
  if (channel_id == 0 || channel_id > channels_.size())
    throw std::invalid_argument("McapWriter::write: unknown channel id");
  const Channel& c = channels_[channel_id - 1];
  // A chunk is read on its own: the schema and channel go into the first chunk using them.
  if (c.schema_id != 0 && !schema_in_file_[c.schema_id - 1]) {
    const auto r = schema_record(schemas_[c.schema_id - 1]);
    chunk_.insert(chunk_.end(), r.begin(), r.end());
    schema_in_file_[c.schema_id - 1] = true;
  }
  if (!channel_in_file_[channel_id - 1]) {
    const auto r = channel_record(c);
    chunk_.insert(chunk_.end(), r.begin(), r.end());
    channel_in_file_[channel_id - 1] = true;
  }
  Bytes m;
  m.u16(channel_id);
  m.u32(sequence_[channel_id - 1]++);
  m.u64(log_time_ns);
  m.u64(publish_time_ns);
  m.raw(data);
  const bool first_in_chunk = chunk_entries_.empty();
  chunk_entries_[channel_id].emplace_back(log_time_ns, chunk_.size());
  const auto r = mcap_record(op(McapOp::Message), m);
  chunk_.insert(chunk_.end(), r.begin(), r.end());
  chunk_start_ns_ = first_in_chunk ? log_time_ns : std::min(chunk_start_ns_, log_time_ns);
  chunk_end_ns_ = first_in_chunk ? log_time_ns : std::max(chunk_end_ns_, log_time_ns);
  start_ns_ = message_count_ == 0 ? log_time_ns : std::min(start_ns_, log_time_ns);
  end_ns_ = message_count_ == 0 ? log_time_ns : std::max(end_ns_, log_time_ns);
  ++message_count_;
  ++channel_counts_[channel_id];
  if (chunk_.size() >= options_.chunk_bytes) close_chunk();
}

void McapWriter::close_chunk() {
  if (chunk_.empty()) return;
  Bytes c;
  c.u64(chunk_start_ns_);
  c.u64(chunk_end_ns_);
  c.u64(chunk_.size());         // uncompressed_size
  c.u32(crc32_of(chunk_));      // uncompressed_crc
  c.str("");                    // compression: none
  c.u64(chunk_.size());
  c.raw(chunk_);
  const std::uint64_t chunk_start = offset_;
  const auto chunk_record = mcap_record(op(McapOp::Chunk), c);
  emit(chunk_record);
  // One MessageIndex per channel in the chunk; offsets within the chunk's records.
  Bytes offsets;
  const std::uint64_t index_start = offset_;
  for (auto& [channel, entries] : chunk_entries_) {
    std::stable_sort(entries.begin(), entries.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    offsets.u16(channel);
    offsets.u64(offset_);
    Bytes mi;
    mi.u16(channel);
    mi.u32(static_cast<std::uint32_t>(entries.size() * 16));
    for (const auto& [t, off] : entries) { mi.u64(t); mi.u64(off); }
    emit(mcap_record(op(McapOp::MessageIndex), mi));
  }
  Bytes ci;
  ci.u64(chunk_start_ns_);
  ci.u64(chunk_end_ns_);
  ci.u64(chunk_start);
  ci.u64(chunk_record.size());
  ci.u32(static_cast<std::uint32_t>(offsets.v.size()));
  ci.raw(offsets.v);
  ci.u64(offset_ - index_start);  // message_index_length
  ci.str("");
  ci.u64(chunk_.size());          // compressed_size: stored as is
  ci.u64(chunk_.size());
  chunk_indexes_.push_back(mcap_record(op(McapOp::ChunkIndex), ci));
  chunk_.clear();
  chunk_entries_.clear();
}

std::uint64_t McapWriter::write_summary() {
  std::vector<Group> groups;
  const auto group = [&](McapOp opcode, const auto& write_records) {
    const std::uint64_t start = offset_;
    write_records();
    if (offset_ > start) groups.push_back({opcode, start, offset_});
  };
  group(McapOp::Schema, [&] { for (const auto& s : schemas_) emit(schema_record(s)); });
  group(McapOp::Channel, [&] { for (const auto& c : channels_) emit(channel_record(c)); });
  group(McapOp::Statistics, [&] {
    Bytes s;
    s.u64(message_count_);
    s.u16(static_cast<std::uint16_t>(schemas_.size()));
    s.u32(static_cast<std::uint32_t>(channels_.size()));
    s.u32(0);  // attachments
    s.u32(0);  // metadata
    s.u32(chunk_count());
    s.u64(start_ns_);
    s.u64(end_ns_);
    Bytes counts;
    for (const auto& [id, n] : channel_counts_) { counts.u16(id); counts.u64(n); }
    s.u32(static_cast<std::uint32_t>(counts.v.size()));
    s.raw(counts.v);
    emit(mcap_record(op(McapOp::Statistics), s));
  });
  group(McapOp::ChunkIndex, [&] { for (const auto& r : chunk_indexes_) emit(r); });
  const std::uint64_t summary_offset_start = offset_;
  for (const auto& g : groups) {
    Bytes so;
    so.u8(op(g.opcode));
    so.u64(g.start);
    so.u64(g.end - g.start);
    emit(mcap_record(op(McapOp::SummaryOffset), so));
  }
  return summary_offset_start;
}

bool McapWriter::finish() {
  if (finished_) return ok();
  finished_ = true;
  close_chunk();
  Bytes data_end;
  data_end.u32(data_crc_);  // CRC-32 of every byte before this record, magic included
  emit(mcap_record(op(McapOp::DataEnd), data_end));
  const std::uint64_t summary_start = offset_;
  data_crc_ = 0;  // from here emit() keeps the summary CRC
  const std::uint64_t summary_offset_start = write_summary();
  // The footer's CRC covers the summary and summary offset sections and the footer up to
  // and including its summary_offset_start field.
  Bytes footer;
  footer.u8(op(McapOp::Footer));
  footer.u64(8 + 8 + 4);
  footer.u64(summary_start);
  footer.u64(summary_offset_start);
  emit(footer.v);
  Bytes tail;
  tail.u32(data_crc_);
  tail.raw(kMcapMagic);
  emit(tail.v);
  out_.flush();
  return ok();
}

}  // namespace rig::record
