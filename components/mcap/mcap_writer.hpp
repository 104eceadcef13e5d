#pragma once
// A small MCAP writer (MCAP format version 0, https://mcap.dev/spec), written for the recorder's
// run.mcap. No compression, one writer thread; no dependency beyond the C++ library and POSIX.
//
// File layout written (every record is <opcode u8><content length u64><content>, little
// endian; strings are <u32 length><bytes>, byte arrays <u32 length><bytes> unless noted, maps
// <u32 byte length><key value>...):
//
//   magic              0x89 M C A P 0x30 \r \n
//   Header      0x01   profile, library
//   Schema      0x03   id u16, name, encoding, data             } as added, before any chunk
//   Channel     0x04   id u16, schema_id u16, topic,            } that holds their messages
//                      message_encoding, metadata map
//   Metadata    0x0C   name, map<string,string>                  (as added)
//   Chunk       0x06   message_start_time u64, message_end_time u64, uncompressed_size u64,
//                      uncompressed_crc u32, compression "" , records <u64 length><Message...>
//   Message     0x05   (inside chunks) channel_id u16, sequence u32, log_time u64,
//                      publish_time u64, data (the rest of the record)
//   MessageIndex 0x07  after each chunk, one per channel with messages in it (ascending ids):
//                      channel_id u16, <u32 byte length>(log_time u64, offset u64)...; the
//                      offset is the Message's position in the chunk's records
//   ...more chunks and their message indexes, each chunk cut at WriterOptions::chunk_size
//   DataEnd     0x0F   data_section_crc u32 (CRC-32 of every byte from the leading magic to
//                      the DataEnd record)
//   summary section (its start in the footer):
//     Schema...  Channel...  (repeated)
//     Statistics 0x0B  message_count u64, schema_count u16, channel_count u32,
//                      attachment_count u32, metadata_count u32, chunk_count u32,
//                      message_start_time u64, message_end_time u64,
//                      channel_message_counts map<u16,u64>
//     MetadataIndex 0x0D  offset u64, length u64, name          one per Metadata
//     ChunkIndex 0x08  message_start_time, message_end_time, chunk_start_offset,
//                      chunk_length (whole record), message_index_offsets map<u16,u64>,
//                      message_index_length, compression "", compressed_size,
//                      uncompressed_size                          one per Chunk
//   summary offset section:
//     SummaryOffset 0x0E  group_opcode u8, group_start u64, group_length u64, one per group
//                          above (schemas, channels, statistics, metadata indexes, chunk indexes)
//   Footer      0x02   summary_start u64, summary_offset_start u64, summary_crc u32 (CRC-32
//                      from summary_start through the footer's summary_offset_start field)
//   magic
//
// CRC-32 is the IEEE 802.3 one (reflected polynomial 0xEDB88320, initial and final xor
// 0xFFFFFFFF), as the specification asks.
//
// Crash behaviour: the file is written as PATH.part; close() completes it, fsyncs it and
// renames it to PATH. A writer destroyed without close() (or a process killed) leaves only
// PATH.part, never PATH: a file named PATH is always a complete, indexed MCAP file.
//
// Errors: every I/O error is kept (the first one, error()), later calls do nothing, close()
// returns false and leaves PATH.part. Nothing throws after construction.

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace pgpc::mcap {

/// CRC-32 (IEEE) of [data, data + size), continuing from `crc` (0 to start).
std::uint32_t crc32(const void* data, std::size_t size, std::uint32_t crc = 0) noexcept;

struct WriterOptions {
  std::string profile;                ///< Header.profile ("" = none of the well-known ones)
  std::string library = "pgpc mcap";  ///< Header.library
  std::size_t chunk_size = 1u << 20;  ///< a chunk is written once its records reach this
};

class Writer {
 public:
  using Metadata = std::map<std::string, std::string>;

  /// Creates PATH.part (replacing an old one) and writes the magic and the header. Throws
  /// std::runtime_error naming the file if it cannot be created.
  explicit Writer(std::string path, WriterOptions options = {});
  ~Writer();  ///< without close(): PATH.part stays, incomplete (no summary, no footer)
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// A Schema record (written at once); its id (1, 2, ...).
  std::uint16_t add_schema(const std::string& name, const std::string& encoding,
                           const std::string& data);
  /// A Channel record (written at once); its id (0, 1, ...).
  std::uint16_t add_channel(std::uint16_t schema_id, const std::string& topic,
                            const std::string& message_encoding, const Metadata& metadata = {});
  /// A Metadata record (written at once) and its index in the summary.
  void add_metadata(const std::string& name, const Metadata& metadata);

  /// One message into the current chunk (the chunk goes to the file once it is full). An
  /// unknown channel id is refused (false, nothing written).
  bool write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time,
             std::uint64_t publish_time, const void* data, std::size_t size);

  /// The last chunk, DataEnd, the summary, the summary offsets, the footer and the magic; then
  /// fsync and rename PATH.part -> PATH. False (PATH.part left) on any error, also an earlier
  /// one. Once only; later calls return the first result.
  bool close();

  /// The first I/O error ("" if none).
  const std::string& error() const noexcept { return error_; }
  const std::string& path() const noexcept { return path_; }
  std::string part_path() const { return path_ + ".part"; }
  std::uint64_t message_count() const noexcept { return message_count_; }
  std::uint32_t chunk_count() const noexcept { return static_cast<std::uint32_t>(chunks_.size()); }

 private:
  struct ChunkIndex {
    std::uint64_t start_time, end_time, offset, length, uncompressed_size;
    std::vector<std::pair<std::uint16_t, std::uint64_t>> message_index_offsets;
    std::uint64_t message_index_length;
  };
  struct ChannelInfo {
    std::uint16_t schema_id;
    std::string topic, message_encoding;
    Metadata metadata;
    std::uint64_t messages = 0;
    std::vector<std::pair<std::uint64_t, std::uint64_t>> index;  ///< this chunk's (time, offset)
  };
  struct SchemaInfo {
    std::string name, encoding, data;
  };
  struct MetadataIndex {
    std::uint64_t offset, length;
    std::string name;
  };

  void flush_chunk();
  void emit(const std::uint8_t* data, std::size_t size);  ///< to the file; position, crc_
  void emit(const std::vector<std::uint8_t>& bytes) { emit(bytes.data(), bytes.size()); }
  void fail(const std::string& what);

  std::string path_;
  WriterOptions options_;
  int fd_ = -1;
  std::string error_;
  bool closed_ = false;
  bool close_result_ = false;
  std::uint64_t position_ = 0;
  std::uint32_t crc_ = 0;              ///< of the data section, then of the summary on
  std::vector<SchemaInfo> schemas_;    ///< id = index + 1
  std::vector<ChannelInfo> channels_;  ///< id = index
  std::vector<MetadataIndex> metadata_;
  std::vector<ChunkIndex> chunks_;
  std::vector<std::uint8_t> chunk_;   ///< the open chunk's records
  std::vector<std::uint8_t> record_;  ///< scratch for one record
  std::uint64_t chunk_start_ = 0, chunk_end_ = 0;
  std::uint64_t message_count_ = 0, start_time_ = 0, end_time_ = 0;
};

}  // namespace pgpc::mcap
