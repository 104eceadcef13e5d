#include "mcap/mcap_writer.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <limits>
#include <stdexcept>

namespace pgpc::mcap {
namespace {

constexpr std::uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', 0x30, '\r', '\n'};

enum Opcode : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

constexpr std::size_t kRecordPrefix = 1 + 8;  // opcode, content length

std::array<std::uint32_t, 256> make_crc_table() {
  std::array<std::uint32_t, 256> table{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int bit = 0; bit < 8; ++bit) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    table[i] = c;
  }
  return table;
}

/// Little-endian appenders over a byte vector.
struct Bytes {
  std::vector<std::uint8_t>& b;
  void u8(std::uint8_t v) { b.push_back(v); }
  void uint(std::uint64_t v, int size) {
    for (int i = 0; i < size; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  void u16(std::uint16_t v) { uint(v, 2); }
  void u32(std::uint32_t v) { uint(v, 4); }
  void u64(std::uint64_t v) { uint(v, 8); }
  void raw(const void* data, std::size_t size) {
    const auto* p = static_cast<const std::uint8_t*>(data);
    b.insert(b.end(), p, p + size);
  }
  void str(const std::string& s) {  // String and Bytes: u32 length prefix
    u32(static_cast<std::uint32_t>(s.size()));
    raw(s.data(), s.size());
  }
  void string_map(const Writer::Metadata& m) {
    const std::size_t at = b.size();
    u32(0);
    for (const auto& [key, value] : m) {
      str(key);
      str(value);
    }
    patch32(at, b.size() - at - 4);
  }
  void patch32(std::size_t at, std::size_t v) {
    for (std::size_t i = 0; i < 4; ++i) b[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
  }
  void patch64(std::size_t at, std::uint64_t v) {
    for (std::size_t i = 0; i < 8; ++i) b[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
  }
  /// Starts a record: opcode and a length patched by end().
  std::size_t begin(std::uint8_t opcode) {
    const std::size_t at = b.size();
    u8(opcode);
    u64(0);
    return at;
  }
  void end(std::size_t at) { patch64(at + 1, b.size() - at - kRecordPrefix); }
};

bool write_fully(int fd, const std::uint8_t* data, std::size_t size) {
  while (size > 0) {
    const ssize_t n = ::write(fd, data, size);
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    data += n;
    size -= static_cast<std::size_t>(n);
  }
  return true;
}

}  // namespace

std::uint32_t crc32(const void* data, std::size_t size, std::uint32_t crc) noexcept {
  static const std::array<std::uint32_t, 256> table = make_crc_table();
  const auto* p = static_cast<const std::uint8_t*>(data);
  std::uint32_t c = crc ^ 0xFFFFFFFFu;
  for (std::size_t i = 0; i < size; ++i) c = table[(c ^ p[i]) & 0xFFu] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

Writer::Writer(std::string path, WriterOptions options)
    : path_(std::move(path)), options_(std::move(options)) {
  const std::string part = part_path();
  fd_ = ::open(part.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    throw std::runtime_error(part + ": cannot create: " + std::strerror(errno));
  }
  chunk_.reserve(options_.chunk_size + 4096);
  record_.reserve(4096);
  emit(kMagic, sizeof kMagic);
  record_.clear();
  Bytes r{record_};
  const std::size_t at = r.begin(kHeader);
  r.str(options_.profile);
  r.str(options_.library);
  r.end(at);
  emit(record_);
}

Writer::~Writer() {
  if (fd_ >= 0) ::close(fd_);
}

void Writer::fail(const std::string& what) {
  if (error_.empty()) error_ = part_path() + ": " + what + ": " + std::strerror(errno);
}

void Writer::emit(const std::uint8_t* data, std::size_t size) {
  if (!error_.empty() || fd_ < 0) return;
  if (!write_fully(fd_, data, size)) {
    fail("write");
    return;
  }
  position_ += size;
  crc_ = crc32(data, size, crc_);
}

std::uint16_t Writer::add_schema(const std::string& name, const std::string& encoding,
                                 const std::string& data) {
  schemas_.push_back({name, encoding, data});
  const auto id = static_cast<std::uint16_t>(schemas_.size());
  record_.clear();
  Bytes r{record_};
  const std::size_t at = r.begin(kSchema);
  r.u16(id);
  r.str(name);
  r.str(encoding);
  r.str(data);
  r.end(at);
  emit(record_);
  return id;
}

std::uint16_t Writer::add_channel(std::uint16_t schema_id, const std::string& topic,
                                  const std::string& message_encoding, const Metadata& metadata) {
  const auto id = static_cast<std::uint16_t>(channels_.size());
  ChannelInfo channel{schema_id, topic, message_encoding, metadata, 0, {}};
  channel.index.reserve(1024);
  channels_.push_back(std::move(channel));
  record_.clear();
  Bytes r{record_};
  const std::size_t at = r.begin(kChannel);
  r.u16(id);
  r.u16(schema_id);
  r.str(topic);
  r.str(message_encoding);
  r.string_map(metadata);
  r.end(at);
  emit(record_);
  return id;
}

void Writer::add_metadata(const std::string& name, const Metadata& metadata) {
  record_.clear();
  Bytes r{record_};
  const std::size_t at = r.begin(kMetadata);
  r.str(name);
  r.string_map(metadata);
  r.end(at);
  metadata_.push_back({position_, record_.size(), name});
  emit(record_);
}

bool Writer::write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time,
                   std::uint64_t publish_time, const void* data, std::size_t size) {
  if (closed_ || channel_id >= channels_.size()) return false;
  if (!error_.empty()) return false;
  ChannelInfo& channel = channels_[channel_id];
  channel.index.emplace_back(log_time, chunk_.size());
  Bytes c{chunk_};
  const std::size_t at = c.begin(kMessage);
  c.u16(channel_id);
  c.u32(sequence);
  c.u64(log_time);
  c.u64(publish_time);
  c.raw(data, size);
  c.end(at);
  if (message_count_ == 0 || log_time < start_time_) start_time_ = log_time;
  if (message_count_ == 0 || log_time > end_time_) end_time_ = log_time;
  const bool first_in_chunk = at == 0;
  if (first_in_chunk || log_time < chunk_start_) chunk_start_ = log_time;
  if (first_in_chunk || log_time > chunk_end_) chunk_end_ = log_time;
  ++channel.messages;
  ++message_count_;
  if (chunk_.size() >= options_.chunk_size) flush_chunk();
  return true;
}

void Writer::flush_chunk() {
  if (chunk_.empty()) return;
  ChunkIndex index{};
  index.start_time = chunk_start_;
  index.end_time = chunk_end_;
  index.offset = position_;
  index.uncompressed_size = chunk_.size();
  record_.clear();
  Bytes r{record_};
  r.u8(kChunk);
  r.u64(8 + 8 + 8 + 4 + 4 + 8 + chunk_.size());
  r.u64(chunk_start_);
  r.u64(chunk_end_);
  r.u64(chunk_.size());
  r.u32(crc32(chunk_.data(), chunk_.size()));
  r.str("");  // compression: none
  r.u64(chunk_.size());
  emit(record_);
  emit(chunk_);
  index.length = record_.size() + chunk_.size();

  const std::uint64_t indexes_start = position_;
  for (std::size_t id = 0; id < channels_.size(); ++id) {
    ChannelInfo& channel = channels_[id];
    if (channel.index.empty()) continue;
    index.message_index_offsets.emplace_back(static_cast<std::uint16_t>(id), position_);
    record_.clear();
    Bytes m{record_};
    const std::size_t at = m.begin(kMessageIndex);
    m.u16(static_cast<std::uint16_t>(id));
    m.u32(static_cast<std::uint32_t>(channel.index.size() * 16));
    for (const auto& [time, offset] : channel.index) {
      m.u64(time);
      m.u64(offset);
    }
    m.end(at);
    emit(record_);
    channel.index.clear();
  }
  index.message_index_length = position_ - indexes_start;
  chunks_.push_back(std::move(index));
  chunk_.clear();
  chunk_start_ = chunk_end_ = 0;
}

bool Writer::close() {
  if (closed_) return close_result_;
  closed_ = true;
  flush_chunk();

  // Data End: the CRC of everything before it.
  record_.clear();
  {
    Bytes r{record_};
    const std::size_t at = r.begin(kDataEnd);
    r.u32(crc_);
    r.end(at);
  }
  emit(record_);

  // The summary, its CRC from here on.
  crc_ = 0;
  const std::uint64_t summary_start = position_;
  struct Group {
    std::uint8_t opcode;
    std::uint64_t start, length;
  };
  std::vector<Group> groups;
  const auto group = [&](std::uint8_t opcode, std::uint64_t start) {
    if (position_ > start) groups.push_back({opcode, start, position_ - start});
  };

  std::uint64_t start = position_;
  for (std::size_t i = 0; i < schemas_.size(); ++i) {
    record_.clear();
    Bytes r{record_};
    const std::size_t at = r.begin(kSchema);
    r.u16(static_cast<std::uint16_t>(i + 1));
    r.str(schemas_[i].name);
    r.str(schemas_[i].encoding);
    r.str(schemas_[i].data);
    r.end(at);
    emit(record_);
  }
  group(kSchema, start);

  start = position_;
  for (std::size_t i = 0; i < channels_.size(); ++i) {
    const ChannelInfo& c = channels_[i];
    record_.clear();
    Bytes r{record_};
    const std::size_t at = r.begin(kChannel);
    r.u16(static_cast<std::uint16_t>(i));
    r.u16(c.schema_id);
    r.str(c.topic);
    r.str(c.message_encoding);
    r.string_map(c.metadata);
    r.end(at);
    emit(record_);
  }
  group(kChannel, start);

  start = position_;
  {
    record_.clear();
    Bytes r{record_};
    const std::size_t at = r.begin(kStatistics);
    r.u64(message_count_);
    r.u16(static_cast<std::uint16_t>(schemas_.size()));
    r.u32(static_cast<std::uint32_t>(channels_.size()));
    r.u32(0);  // attachments
    r.u32(static_cast<std::uint32_t>(metadata_.size()));
    r.u32(static_cast<std::uint32_t>(chunks_.size()));
    r.u64(start_time_);
    r.u64(end_time_);
    const std::size_t map_at = record_.size();
    r.u32(0);
    for (std::size_t i = 0; i < channels_.size(); ++i) {
      r.u16(static_cast<std::uint16_t>(i));
      r.u64(channels_[i].messages);
    }
    r.patch32(map_at, record_.size() - map_at - 4);
    r.end(at);
    emit(record_);
  }
  group(kStatistics, start);

  start = position_;
  for (const MetadataIndex& m : metadata_) {
    record_.clear();
    Bytes r{record_};
    const std::size_t at = r.begin(kMetadataIndex);
    r.u64(m.offset);
    r.u64(m.length);
    r.str(m.name);
    r.end(at);
    emit(record_);
  }
  group(kMetadataIndex, start);

  start = position_;
  for (const ChunkIndex& c : chunks_) {
    record_.clear();
    Bytes r{record_};
    const std::size_t at = r.begin(kChunkIndex);
    r.u64(c.start_time);
    r.u64(c.end_time);
    r.u64(c.offset);
    r.u64(c.length);
    r.u32(static_cast<std::uint32_t>(c.message_index_offsets.size() * (2 + 8)));
    for (const auto& [channel, offset] : c.message_index_offsets) {
      r.u16(channel);
      r.u64(offset);
    }
    r.u64(c.message_index_length);
    r.str("");
    r.u64(c.uncompressed_size);  // compressed_size: no compression
    r.u64(c.uncompressed_size);
    r.end(at);
    emit(record_);
  }
  group(kChunkIndex, start);

  const std::uint64_t summary_offset_start = position_;
  for (const Group& g : groups) {
    record_.clear();
    Bytes r{record_};
    const std::size_t at = r.begin(kSummaryOffset);
    r.u8(g.opcode);
    r.u64(g.start);
    r.u64(g.length);
    r.end(at);
    emit(record_);
  }

  record_.clear();
  {
    Bytes r{record_};
    r.u8(kFooter);
    r.u64(8 + 8 + 4);
    r.u64(summary_start);
    r.u64(summary_offset_start);
    r.u32(crc32(record_.data(), record_.size(), crc_));
    r.raw(kMagic, sizeof kMagic);
  }
  emit(record_);

  if (error_.empty() && ::fsync(fd_) != 0) fail("fsync");
  if (::close(fd_) != 0) fail("close");
  fd_ = -1;
  if (error_.empty() && std::rename(part_path().c_str(), path_.c_str()) != 0) {
    fail("rename to " + path_);
  }
  close_result_ = error_.empty();
  return close_result_;
}

}  // namespace pgpc::mcap
