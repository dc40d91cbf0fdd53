#include "record/mcap_reader.hpp"

#include <algorithm>
#include <stdexcept>
#include <string_view>

#include "record/mcap_bytes.hpp"
#include "record/mcap_writer.hpp"

namespace rig::record {

namespace {

struct BadFile {
  std::uint64_t offset;
  std::string what;
};

// A bounded view of the file: every read checks that it stays inside [pos, end).
class Cursor {
 public:
  Cursor(std::span<const std::uint8_t> file, std::uint64_t begin, std::uint64_t end)
      : file_(file), pos_(begin), end_(end) {}
  std::uint64_t pos() const { return pos_; }
  std::uint64_t end() const { return end_; }
  bool done() const { return pos_ >= end_; }
  void need(std::uint64_t n, const char* what) const {
    if (n > end_ - pos_) throw BadFile{pos_, std::string(what) + " runs past its end"};
  }
  template <typename T> T le(const char* what) {
    need(sizeof(T), what);
    T v = 0;
    for (std::size_t i = 0; i < sizeof(T); ++i) v |= static_cast<T>(T(file_[pos_ + i]) << (8 * i));
    pos_ += sizeof(T);
    return v;
  }
  std::span<const std::uint8_t> take(std::uint64_t n, const char* what) {
    need(n, what);
    auto s = file_.subspan(pos_, n);
    pos_ += n;
    return s;
  }
  std::string str(const char* what) {
    const auto n = le<std::uint32_t>(what);
    const auto s = take(n, what);
    return {s.begin(), s.end()};
  }
  std::map<std::string, std::string> string_map(const char* what) {
    const auto n = le<std::uint32_t>(what);
    Cursor inner(file_, pos_, pos_ + (need(n, what), n));
    pos_ += n;
    std::map<std::string, std::string> m;
    while (!inner.done()) { auto k = inner.str(what); m[k] = inner.str(what); }
    return m;
  }

 private:
  std::span<const std::uint8_t> file_;
  std::uint64_t pos_, end_;
};

struct Record {
  std::uint64_t start;  // offset of its opcode
  std::uint8_t opcode;
  Cursor content;
};

Record next_record(Cursor& c, std::span<const std::uint8_t> file) {
  const auto start = c.pos();
  const auto opcode = c.le<std::uint8_t>("record opcode");
  const auto length = c.le<std::uint64_t>("record length");
  c.need(length, "record");
  Record r{start, opcode, Cursor(file, c.pos(), c.pos() + length)};
  c.take(length, "record");
  return r;
}

McapSchemaInfo parse_schema(Cursor& c) {
  McapSchemaInfo s;
  s.id = c.le<std::uint16_t>("Schema.id");
  s.name = c.str("Schema.name");
  s.encoding = c.str("Schema.encoding");
  s.data = c.str("Schema.data");
  return s;
}

McapChannelInfo parse_channel(Cursor& c) {
  McapChannelInfo ch;
  ch.id = c.le<std::uint16_t>("Channel.id");
  ch.schema_id = c.le<std::uint16_t>("Channel.schema_id");
  ch.topic = c.str("Channel.topic");
  ch.message_encoding = c.str("Channel.message_encoding");
  ch.metadata = c.string_map("Channel.metadata");
  return ch;
}

constexpr std::uint8_t op(McapOp o) { return static_cast<std::uint8_t>(o); }

// What one chunk held: where each message record starts within it, for its index.
struct ChunkSeen {
  std::uint64_t start, length;
  std::map<std::uint64_t, std::size_t> message_at;  // offset in records -> message number
  std::map<std::uint16_t, std::uint64_t> index_offsets;
  std::uint64_t index_end = 0;
};

class Parser {
 public:
  explicit Parser(std::span<const std::uint8_t> file) : file_(file) {}
  McapContents run();

 private:
  void add_schema(const McapSchemaInfo& s, std::uint64_t at);
  void add_channel(const McapChannelInfo& c, std::uint64_t at);
  void read_chunk(Record& r);
  void read_message_index(Record& r);
  std::uint64_t read_data_section(Cursor& c);
  void read_summary(std::uint64_t summary_start, std::uint64_t summary_offset_start,
                    std::uint64_t footer_at);
  void check_chunk_index(Cursor& c, std::uint64_t at, std::size_t& chunk_number);

  std::span<const std::uint8_t> file_;
  McapContents out_;
  std::vector<ChunkSeen> chunks_;
};

void Parser::add_schema(const McapSchemaInfo& s, std::uint64_t at) {
  if (s.id == 0) throw BadFile{at, "Schema id 0"};
  const auto same = std::find_if(out_.schemas.begin(), out_.schemas.end(),
                                 [&](const auto& x) { return x.id == s.id; });
  if (same == out_.schemas.end()) out_.schemas.push_back(s);
  else if (!(*same == s)) throw BadFile{at, "Schema " + std::to_string(s.id) + " redefined differently"};
}

void Parser::add_channel(const McapChannelInfo& c, std::uint64_t at) {
  if (c.schema_id != 0 && std::none_of(out_.schemas.begin(), out_.schemas.end(),
                                       [&](const auto& s) { return s.id == c.schema_id; }))
    throw BadFile{at, "Channel " + std::to_string(c.id) + " names an unknown schema"};
  const auto same = std::find_if(out_.channels.begin(), out_.channels.end(),
                                 [&](const auto& x) { return x.id == c.id; });
  if (same == out_.channels.end()) out_.channels.push_back(c);
  else if (!(*same == c)) throw BadFile{at, "Channel " + std::to_string(c.id) + " redefined differently"};
}

void Parser::read_chunk(Record& r) {
  Cursor& c = r.content;
  const auto start_ns = c.le<std::uint64_t>("Chunk.message_start_time");
  const auto end_ns = c.le<std::uint64_t>("Chunk.message_end_time");
  const auto size = c.le<std::uint64_t>("Chunk.uncompressed_size");
  const auto crc = c.le<std::uint32_t>("Chunk.uncompressed_crc");
  if (c.str("Chunk.compression") != "") throw BadFile{r.start, "compressed chunk (only \"\" is read)"};
  const auto records_length = c.le<std::uint64_t>("Chunk.records length");
  const auto records_at = c.pos();
  const auto records = c.take(records_length, "Chunk.records");
  if (records_length != size) throw BadFile{r.start, "Chunk.uncompressed_size differs from its records"};
  if (crc != 0 && crc32_of(records) != crc) throw BadFile{r.start, "Chunk CRC mismatch"};
  ChunkSeen seen{r.start, c.end() - r.start, {}, {}, 0};
  Cursor inner(file_, records_at, records_at + records_length);
  while (!inner.done()) {
    Record rec = next_record(inner, file_);
    if (rec.opcode == op(McapOp::Schema)) add_schema(parse_schema(rec.content), rec.start);
    else if (rec.opcode == op(McapOp::Channel)) add_channel(parse_channel(rec.content), rec.start);
    else if (rec.opcode != op(McapOp::Message)) throw BadFile{rec.start, "record of opcode " + std::to_string(rec.opcode) + " inside a chunk"};
    if (rec.opcode != op(McapOp::Message)) continue;
    McapMessage m;
    m.channel_id = rec.content.le<std::uint16_t>("Message.channel_id");
    m.sequence = rec.content.le<std::uint32_t>("Message.sequence");
    m.log_time_ns = rec.content.le<std::uint64_t>("Message.log_time");
    m.publish_time_ns = rec.content.le<std::uint64_t>("Message.publish_time");
    const auto data = rec.content.take(rec.content.end() - rec.content.pos(), "Message.data");
    m.data.assign(data.begin(), data.end());
    if (std::none_of(out_.channels.begin(), out_.channels.end(), [&](const auto& ch) { return ch.id == m.channel_id; }))
      throw BadFile{rec.start, "Message on channel " + std::to_string(m.channel_id) + " before its Channel record"};
    if (m.log_time_ns < start_ns || m.log_time_ns > end_ns) throw BadFile{rec.start, "Message outside its chunk's time range"};
    seen.message_at[rec.start - records_at] = out_.messages.size();
    out_.messages.push_back(std::move(m));
  }
  chunks_.push_back(std::move(seen));
}

void Parser::read_message_index(Record& r) {
  if (chunks_.empty()) throw BadFile{r.start, "MessageIndex before any chunk"};
  ChunkSeen& chunk = chunks_.back();
  Cursor& c = r.content;
  const auto channel = c.le<std::uint16_t>("MessageIndex.channel_id");
  const auto length = c.le<std::uint32_t>("MessageIndex.records length");
  if (length % 16 != 0 || length != c.end() - c.pos()) throw BadFile{r.start, "MessageIndex.records length"};
  chunk.index_offsets[channel] = r.start;
  chunk.index_end = r.content.end();
  std::uint64_t previous_ns = 0;
  while (!c.done()) {
    const auto t = c.le<std::uint64_t>("MessageIndex entry");
    const auto at = c.le<std::uint64_t>("MessageIndex entry");
    const auto m = chunk.message_at.find(at);
    if (m == chunk.message_at.end()) throw BadFile{r.start, "MessageIndex entry points at no message"};
    const McapMessage& msg = out_.messages[m->second];
    if (msg.channel_id != channel || msg.log_time_ns != t)
      throw BadFile{r.start, "MessageIndex entry differs from its message"};
    if (t < previous_ns) throw BadFile{r.start, "MessageIndex entries not in log-time order"};
    previous_ns = t;
  }
}

std::uint64_t Parser::read_data_section(Cursor& c) {
  while (true) {
    Record r = next_record(c, file_);
    switch (static_cast<McapOp>(r.opcode)) {
      case McapOp::Schema: add_schema(parse_schema(r.content), r.start); break;
      case McapOp::Channel: add_channel(parse_channel(r.content), r.start); break;
      case McapOp::Chunk: read_chunk(r); break;
      case McapOp::MessageIndex: read_message_index(r); break;
      case McapOp::DataEnd: {
        const auto crc = r.content.le<std::uint32_t>("DataEnd.data_section_crc");
        if (crc != 0 && crc != crc32_of(file_.subspan(0, r.start)))
          throw BadFile{r.start, "DataEnd CRC mismatch"};
        return c.pos();
      }
      case McapOp::Message: throw BadFile{r.start, "Message outside a chunk (this writer chunks all)"};
      default: throw BadFile{r.start, "unexpected opcode " + std::to_string(r.opcode) + " in the data section"};
    }
  }
}

void Parser::check_chunk_index(Cursor& c, std::uint64_t at, std::size_t& chunk_number) {
  if (chunk_number >= chunks_.size()) throw BadFile{at, "more ChunkIndex records than chunks"};
  const ChunkSeen& chunk = chunks_[chunk_number++];
  c.le<std::uint64_t>("ChunkIndex.message_start_time");
  c.le<std::uint64_t>("ChunkIndex.message_end_time");
  const auto start = c.le<std::uint64_t>("ChunkIndex.chunk_start_offset");
  const auto length = c.le<std::uint64_t>("ChunkIndex.chunk_length");
  if (start != chunk.start || length != chunk.length) throw BadFile{at, "ChunkIndex points beside its chunk"};
  const auto map_length = c.le<std::uint32_t>("ChunkIndex.message_index_offsets");
  if (map_length % 10 != 0) throw BadFile{at, "ChunkIndex.message_index_offsets length"};
  std::map<std::uint16_t, std::uint64_t> offsets;
  for (std::uint32_t i = 0; i < map_length / 10; ++i) {
    const auto channel = c.le<std::uint16_t>("ChunkIndex.message_index_offsets");
    offsets[channel] = c.le<std::uint64_t>("ChunkIndex.message_index_offsets");
  }
  if (offsets != chunk.index_offsets) throw BadFile{at, "ChunkIndex message index offsets differ from the file"};
  const auto index_length = c.le<std::uint64_t>("ChunkIndex.message_index_length");
  if (!offsets.empty() && index_length != chunk.index_end - offsets.begin()->second)
    throw BadFile{at, "ChunkIndex.message_index_length"};
  if (c.str("ChunkIndex.compression") != "") throw BadFile{at, "ChunkIndex.compression"};
  c.le<std::uint64_t>("ChunkIndex.compressed_size");
  c.le<std::uint64_t>("ChunkIndex.uncompressed_size");
}

void Parser::read_summary(std::uint64_t summary_start, std::uint64_t summary_offset_start,
                          std::uint64_t footer_at) {
  if (summary_start == 0) return;  // no summary: allowed by the format
  Cursor c(file_, summary_start, footer_at);
  std::size_t schemas = 0, channels = 0, chunk_number = 0;
  std::map<std::uint8_t, std::pair<std::uint64_t, std::uint64_t>> groups;  // opcode -> [start, end)
  while (!c.done()) {
    Record r = next_record(c, file_);
    const bool in_offsets = r.start >= summary_offset_start;
    if (in_offsets != (r.opcode == op(McapOp::SummaryOffset))) throw BadFile{r.start, "record on the wrong side of summary_offset_start"};
    if (!in_offsets) {
      auto [g, fresh] = groups.try_emplace(r.opcode, r.start, c.pos());
      if (!fresh && g->second.second != r.start) throw BadFile{r.start, "summary group interrupted"};
      g->second.second = c.pos();
    }
    switch (static_cast<McapOp>(r.opcode)) {
      case McapOp::Schema: {
        const auto s = parse_schema(r.content);
        add_schema(s, r.start);
        ++schemas;
        break;
      }
      case McapOp::Channel: add_channel(parse_channel(r.content), r.start); ++channels; break;
      case McapOp::ChunkIndex: check_chunk_index(r.content, r.start, chunk_number); break;
      case McapOp::Statistics: {
        if (r.content.le<std::uint64_t>("Statistics.message_count") != out_.messages.size())
          throw BadFile{r.start, "Statistics.message_count differs from the messages"};
        if (r.content.le<std::uint16_t>("Statistics.schema_count") != out_.schemas.size())
          throw BadFile{r.start, "Statistics.schema_count"};
        if (r.content.le<std::uint32_t>("Statistics.channel_count") != out_.channels.size())
          throw BadFile{r.start, "Statistics.channel_count"};
        r.content.le<std::uint32_t>("Statistics.attachment_count");
        r.content.le<std::uint32_t>("Statistics.metadata_count");
        if (r.content.le<std::uint32_t>("Statistics.chunk_count") != chunks_.size())
          throw BadFile{r.start, "Statistics.chunk_count"};
        break;
      }
      case McapOp::SummaryOffset: {
        const auto group = r.content.le<std::uint8_t>("SummaryOffset.group_opcode");
        const auto start = r.content.le<std::uint64_t>("SummaryOffset.group_start");
        const auto length = r.content.le<std::uint64_t>("SummaryOffset.group_length");
        const auto g = groups.find(group);
        if (g == groups.end() || g->second.first != start || g->second.second - start != length)
          throw BadFile{r.start, "SummaryOffset points beside its group"};
        break;
      }
      default: throw BadFile{r.start, "unexpected opcode " + std::to_string(r.opcode) + " in the summary"};
    }
  }
  if (chunk_number != chunks_.size()) throw BadFile{summary_start, "a chunk without its ChunkIndex"};
  if (schemas != out_.schemas.size() || channels != out_.channels.size())
    throw BadFile{summary_start, "summary does not repeat every schema and channel"};
}

McapContents Parser::run() {
  constexpr std::uint64_t kMagic = sizeof kMcapMagic, kFooter = 1 + 8 + 8 + 8 + 4;
  const std::span<const std::uint8_t> magic(kMcapMagic);
  if (file_.size() < 2 * kMagic + kFooter) throw BadFile{0, "too short for an MCAP file"};
  if (!std::equal(magic.begin(), magic.end(), file_.begin())) throw BadFile{0, "no leading MCAP magic"};
  if (!std::equal(magic.begin(), magic.end(), file_.end() - kMagic))
    throw BadFile{file_.size() - kMagic, "no trailing MCAP magic"};
  const std::uint64_t footer_at = file_.size() - kMagic - kFooter;
  Cursor fc(file_, footer_at, file_.size() - kMagic);
  if (fc.le<std::uint8_t>("Footer") != op(McapOp::Footer) || fc.le<std::uint64_t>("Footer") != 20)
    throw BadFile{footer_at, "no Footer record before the trailing magic"};
  const auto summary_start = fc.le<std::uint64_t>("Footer.summary_start");
  const auto summary_offset_start = fc.le<std::uint64_t>("Footer.summary_offset_start");
  const auto summary_crc = fc.le<std::uint32_t>("Footer.summary_crc");
  if (summary_start > footer_at || summary_offset_start > footer_at ||
      (summary_start != 0 && summary_offset_start < summary_start))
    throw BadFile{footer_at, "Footer offsets outside the file"};

  Cursor c(file_, kMagic, footer_at);
  Record header = next_record(c, file_);
  if (header.opcode != op(McapOp::Header)) throw BadFile{header.start, "first record is not a Header"};
  out_.profile = header.content.str("Header.profile");
  out_.library = header.content.str("Header.library");
  const auto data_end = read_data_section(c);
  if (summary_start != 0 && summary_start != data_end) throw BadFile{footer_at, "Footer.summary_start is not after DataEnd"};
  if (summary_start != 0 && summary_crc != 0 &&
      summary_crc != crc32_of(file_.subspan(summary_start, footer_at + 1 + 8 + 16 - summary_start)))
    throw BadFile{footer_at, "Footer.summary_crc mismatch"};
  read_summary(summary_start, summary_offset_start == 0 ? footer_at : summary_offset_start, footer_at);
  out_.chunk_count = static_cast<std::uint32_t>(chunks_.size());
  return std::move(out_);
}

}  // namespace

std::optional<McapContents> read_mcap(std::span<const std::uint8_t> file, std::string* error) {
  try {
    return Parser(file).run();
  } catch (const BadFile& e) {
    if (error) *error = "offset " + std::to_string(e.offset) + ": " + e.what;
    return std::nullopt;
  }
}

}  // namespace rig::record
