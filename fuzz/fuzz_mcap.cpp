// fuzz_mcap: the MCAP writer driven by the input, its output read back by read_mcap
// (record/mcap_reader.hpp), and read_mcap on the raw input itself.
// Input: [chunk size byte][schemas 1..4][channels 1..8], then per message: [channel byte]
// [log time delta u16][length byte][that many payload bytes] until the input ends; topics,
// schema names and metadata come from the input too (any bytes, NUL included).
// Oracles: what was written reads back with no error; the same schemas, channels (with
// their metadata) and messages in the same order, each with its channel, per-channel
// sequence number, log time and bytes; the chunk count is the writer's; the file ends with
// the magic. read_mcap on arbitrary bytes fails with "offset N: ..." or returns contents
// whose messages all name a channel it returned.
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "fuzz/fuzz_input.hpp"
#include "record/mcap_reader.hpp"
#include "record/mcap_writer.hpp"

using namespace rig::record;

namespace {

std::string text_of(rig::fuzz::FuzzInput& in, std::size_t max) {
  std::string s;
  for (std::size_t n = in.u8() % (max + 1); n > 0; --n) s += static_cast<char>(in.u8());
  return s;
}

void raw_input_is_refused_or_consistent(const std::uint8_t* data, std::size_t size) {
  std::string error;
  const auto m = read_mcap({data, size}, &error);
  if (!m) {
    RIG_FUZZ_CHECK(error.rfind("offset ", 0) == 0);
    return;
  }
  for (const auto& msg : m->messages) {
    bool known = false;
    for (const auto& c : m->channels) known = known || c.id == msg.channel_id;
    RIG_FUZZ_CHECK(known);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  raw_input_is_refused_or_consistent(data, size);
  rig::fuzz::FuzzInput in(data, size);
  std::ostringstream out;
  McapWriter w(out, {text_of(in, 4), "fuzz", 64 + 64 * std::size_t{in.u8()}});
  std::vector<McapSchemaInfo> schemas;
  for (int n = 1 + in.u8() % 4; n > 0; --n) {
    McapSchemaInfo s{0, text_of(in, 8), "jsonschema", text_of(in, 16)};
    s.id = w.add_schema(s.name, s.encoding, s.data);
    schemas.push_back(s);
  }
  std::vector<McapChannelInfo> channels;
  for (int n = 1 + in.u8() % 8; n > 0; --n) {
    McapChannelInfo c{0, static_cast<std::uint16_t>(in.u8() % (schemas.size() + 1)), text_of(in, 8), "json", {}};
    if (in.u8() & 1) c.metadata[text_of(in, 4)] = text_of(in, 4);
    c.id = w.add_channel(c.schema_id, c.topic, c.message_encoding, c.metadata);
    channels.push_back(c);
  }
  std::vector<McapMessage> written;
  std::map<std::uint16_t, std::uint32_t> sequence;
  std::uint64_t t_ns = 0;
  while (!in.empty() && written.size() < 4096) {
    McapMessage m;
    m.channel_id = static_cast<std::uint16_t>(1 + in.u8() % channels.size());
    const std::uint16_t step = in.u16();
    t_ns = (step & 0x8000) ? t_ns - std::min<std::uint64_t>(t_ns, step & 0x7FFF) : t_ns + step;  // any order
    m.log_time_ns = m.publish_time_ns = t_ns;
    for (int n = in.u8(); n > 0; --n) m.data.push_back(in.u8());
    m.sequence = sequence[m.channel_id]++;
    w.write(m.channel_id, m.log_time_ns, m.publish_time_ns, m.data);
    written.push_back(std::move(m));
  }
  RIG_FUZZ_CHECK(w.finish());
  const std::string file = out.str();
  RIG_FUZZ_CHECK(file.size() >= 8 && file.compare(file.size() - 8, 8, std::string("\x89MCAP0\r\n", 8)) == 0);
  std::string error;
  const auto back = read_mcap({reinterpret_cast<const std::uint8_t*>(file.data()), file.size()}, &error);
  if (!back) rig::fuzz::violated(error.c_str());
  RIG_FUZZ_CHECK(back->chunk_count == w.chunk_count());
  RIG_FUZZ_CHECK(back->schemas.size() == schemas.size() && back->channels.size() == channels.size());
  for (const auto& s : schemas)
    for (const auto& b : back->schemas) RIG_FUZZ_CHECK(b.id != s.id || b == s);
  for (const auto& c : channels)
    for (const auto& b : back->channels) RIG_FUZZ_CHECK(b.id != c.id || b == c);
  RIG_FUZZ_CHECK(back->messages.size() == written.size());
  for (std::size_t i = 0; i < written.size(); ++i) {
    const McapMessage& a = written[i];
    const McapMessage& b = back->messages[i];
    RIG_FUZZ_CHECK(a.channel_id == b.channel_id && a.sequence == b.sequence && a.log_time_ns == b.log_time_ns &&
                   a.publish_time_ns == b.publish_time_ns && a.data == b.data);
  }
  return 0;
}
