// The MCAP writer (components/mcap): the record layout read back by a small independent parser
// here (every record of the data section, summary and summary offsets), the CRCs (chunk, data
// section, summary), the indexes pointing where they say, and the .part file that is never
// named PATH until close() completed it. tests/mcap/check_run.js reads a recorder's run.mcap
// with the npm readers.

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "drive_protocol/crc32.hpp"
#include "mcap/mcap_writer.hpp"

namespace pgpc {
namespace {

namespace fs = std::filesystem;
using Bytes = std::vector<std::uint8_t>;

Bytes read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

std::string temp_path(const std::string& name) {
  const std::string path = ::testing::TempDir() + "/mcap_writer_" + name;
  fs::remove_all(path);
  fs::remove_all(path + ".part");
  return path;
}

/// Little-endian reads with bounds checks (a bad offset fails the test, never reads past).
struct Cursor {
  const Bytes& b;
  std::size_t at;
  std::size_t end;
  bool ok = true;
  std::uint64_t uint(int size) {
    if (at + static_cast<std::size_t>(size) > end) {
      ok = false;
      return 0;
    }
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < static_cast<std::size_t>(size); ++i) {
      v |= static_cast<std::uint64_t>(b[at + i]) << (8 * i);
    }
    at += static_cast<std::size_t>(size);
    return v;
  }
  std::uint8_t u8() { return static_cast<std::uint8_t>(uint(1)); }
  std::uint16_t u16() { return static_cast<std::uint16_t>(uint(2)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(uint(4)); }
  std::uint64_t u64() { return uint(8); }
  std::string str() {
    const std::uint32_t n = u32();
    if (!ok || at + n > end) {
      ok = false;
      return {};
    }
    std::string s(b.begin() + static_cast<std::ptrdiff_t>(at),
                  b.begin() + static_cast<std::ptrdiff_t>(at + n));
    at += n;
    return s;
  }
};

struct Record {
  std::uint8_t opcode;
  std::size_t offset;    ///< of the opcode in the file (or in the chunk's records)
  std::size_t content;   ///< where the content starts
  std::uint64_t length;  ///< of the content
};

/// The records of [begin, end) of `b`; false if a length runs past the end.
bool records(const Bytes& b, std::size_t begin, std::size_t end, std::vector<Record>& out) {
  Cursor c{b, begin, end};
  while (c.at < end) {
    Record r{};
    r.offset = c.at;
    r.opcode = c.u8();
    r.length = c.u64();
    r.content = c.at;
    if (!c.ok || r.length > end - c.at) return false;
    c.at += r.length;
    out.push_back(r);
  }
  return c.at == end;
}

std::uint32_t crc_of(const Bytes& b, std::size_t begin, std::size_t end) {
  return drive_protocol::crc32(b.data() + begin, end - begin);
}

const std::uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', 0x30, '\r', '\n'};

TEST(McapWriter, CrcIsTheIeeeOne) {
  EXPECT_EQ(mcap::crc32("123456789", 9), 0xCBF43926u);
  EXPECT_EQ(mcap::crc32("", 0), 0u);
  // Incremental equals whole.
  EXPECT_EQ(mcap::crc32("56789", 5, mcap::crc32("1234", 4)), 0xCBF43926u);
}

TEST(McapWriter, LayoutIndexesAndCrcsReadBack) {
  const std::string path = temp_path("layout.mcap");
  mcap::WriterOptions options;
  options.chunk_size = 200;  // several chunks
  mcap::Writer writer(path, options);
  const std::uint16_t s1 = writer.add_schema("pgpc::A", "omgidl", "struct A { long x; };");
  const std::uint16_t s2 = writer.add_schema("pgpc::B", "omgidl", "struct B { double y; };");
  EXPECT_EQ(s1, 1);
  EXPECT_EQ(s2, 2);
  const std::uint16_t a = writer.add_channel(s1, "pgpc/a", "cdr");
  const std::uint16_t b = writer.add_channel(s2, "pgpc/b", "cdr", {{"k", "v"}});
  EXPECT_EQ(a, 0);
  EXPECT_EQ(b, 1);
  writer.add_metadata("time", {{"log_time", "receive"}, {"clock", "CLOCK_MONOTONIC"}});
  const std::uint8_t payload[12] = {0, 1, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8};
  std::map<std::uint16_t, std::uint64_t> sent;
  for (std::uint32_t i = 0; i < 20; ++i) {
    const std::uint16_t channel = (i % 3 == 0) ? b : a;
    ASSERT_TRUE(writer.write(channel, i, 1000 + 10 * i, 500 + i, payload, sizeof payload));
    ++sent[channel];
  }
  EXPECT_FALSE(writer.write(7, 0, 0, 0, payload, sizeof payload));  // unknown channel
  EXPECT_FALSE(fs::exists(path));
  EXPECT_TRUE(fs::exists(path + ".part"));
  ASSERT_TRUE(writer.close()) << writer.error();
  EXPECT_TRUE(fs::exists(path));
  EXPECT_FALSE(fs::exists(path + ".part"));
  EXPECT_GT(writer.chunk_count(), 2u);

  const Bytes f = read_file(path);
  ASSERT_GT(f.size(), 16u + 29u);
  ASSERT_TRUE(std::equal(kMagic, kMagic + 8, f.begin()));
  ASSERT_TRUE(std::equal(kMagic, kMagic + 8, f.end() - 8));

  // Footer: the last record before the magic.
  const std::size_t footer = f.size() - 8 - (1 + 8 + 20);
  Cursor fc{f, footer, f.size() - 8};
  ASSERT_EQ(fc.u8(), 0x02);
  ASSERT_EQ(fc.u64(), 20u);
  const std::uint64_t summary_start = fc.u64();
  const std::uint64_t summary_offset_start = fc.u64();
  const std::uint32_t summary_crc = fc.u32();
  ASSERT_TRUE(fc.ok);
  ASSERT_LT(summary_start, summary_offset_start);
  ASSERT_LT(summary_offset_start, footer);
  EXPECT_EQ(summary_crc, crc_of(f, summary_start, footer + 1 + 8 + 16));

  // Data section: header first, data end last, its CRC over everything before it.
  std::vector<Record> data;
  ASSERT_TRUE(records(f, 8, summary_start, data));
  ASSERT_GE(data.size(), 3u);
  EXPECT_EQ(data.front().opcode, 0x01);
  {
    Cursor h{f, data.front().content, data.front().content + data.front().length};
    EXPECT_EQ(h.str(), "");
    EXPECT_EQ(h.str(), "pgpc mcap");
    EXPECT_TRUE(h.ok);
  }
  const Record& data_end = data.back();
  ASSERT_EQ(data_end.opcode, 0x0F);
  ASSERT_EQ(data_end.length, 4u);
  Cursor dc{f, data_end.content, data_end.content + 4};
  EXPECT_EQ(dc.u32(), crc_of(f, 0, data_end.offset));

  // Chunks: CRC of their records, messages inside, and the message indexes after each.
  std::map<std::size_t, std::uint64_t> chunk_offsets;  // offset -> record length
  std::map<std::size_t, bool> message_index_at;
  std::map<std::uint16_t, std::uint64_t> received;
  std::uint64_t messages = 0;
  int schemas = 0, channels = 0, metadata = 0;
  std::size_t metadata_offset = 0, metadata_length = 0;
  for (std::size_t i = 0; i < data.size(); ++i) {
    const Record& r = data[i];
    if (r.opcode == 0x03) ++schemas;
    if (r.opcode == 0x04) ++channels;
    if (r.opcode == 0x0C) {
      ++metadata;
      metadata_offset = r.offset;
      metadata_length = 1 + 8 + r.length;
    }
    if (r.opcode == 0x07) message_index_at[r.offset] = true;
    EXPECT_NE(r.opcode, 0x05) << "a message outside a chunk";
    if (r.opcode != 0x06) continue;
    chunk_offsets[r.offset] = 1 + 8 + r.length;
    Cursor c{f, r.content, r.content + r.length};
    const std::uint64_t start_time = c.u64(), end_time = c.u64();
    const std::uint64_t uncompressed = c.u64();
    const std::uint32_t crc = c.u32();
    EXPECT_EQ(c.str(), "");
    const std::uint64_t size = c.u64();
    ASSERT_TRUE(c.ok);
    ASSERT_EQ(size, uncompressed);
    ASSERT_EQ(c.at + size, r.content + r.length);
    EXPECT_EQ(crc, crc_of(f, c.at, c.at + size));
    std::vector<Record> inner;
    ASSERT_TRUE(records(f, c.at, c.at + size, inner));
    std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> expected_index;
    for (const Record& m : inner) {
      ASSERT_EQ(m.opcode, 0x05);
      Cursor mc{f, m.content, m.content + m.length};
      const std::uint16_t channel = mc.u16();
      mc.u32();
      const std::uint64_t log_time = mc.u64();
      const std::uint64_t publish_time = mc.u64();
      EXPECT_GE(log_time, start_time);
      EXPECT_LE(log_time, end_time);
      EXPECT_EQ(publish_time, 500 + (log_time - 1000) / 10) << "publish time as written";
      ASSERT_EQ(m.length - (2 + 4 + 8 + 8), sizeof payload);
      EXPECT_TRUE(std::equal(payload, payload + sizeof payload,
                             f.begin() + static_cast<std::ptrdiff_t>(mc.at)));
      expected_index[channel].emplace_back(log_time, m.offset - (c.at));
      ++received[channel];
      ++messages;
    }
    // The message indexes right after the chunk, one per channel of it, ascending ids.
    for (const auto& [channel, entries] : expected_index) {
      ++i;
      ASSERT_LT(i, data.size());
      const Record& x = data[i];
      ASSERT_EQ(x.opcode, 0x07);
      Cursor xc{f, x.content, x.content + x.length};
      EXPECT_EQ(xc.u16(), channel);
      ASSERT_EQ(xc.u32(), entries.size() * 16);
      for (const auto& [time, offset] : entries) {
        EXPECT_EQ(xc.u64(), time);
        EXPECT_EQ(xc.u64(), offset);
      }
      EXPECT_TRUE(xc.ok);
      message_index_at[x.offset] = true;
    }
  }
  EXPECT_EQ(schemas, 2);
  EXPECT_EQ(channels, 2);
  EXPECT_EQ(metadata, 1);
  EXPECT_EQ(messages, 20u);
  EXPECT_EQ(received, sent);
  EXPECT_EQ(chunk_offsets.size(), writer.chunk_count());

  // Summary: groups of one opcode each, as the summary offsets say.
  std::vector<Record> summary, offsets;
  ASSERT_TRUE(records(f, summary_start, summary_offset_start, summary));
  ASSERT_TRUE(records(f, summary_offset_start, footer, offsets));
  std::map<std::uint8_t, int> in_summary;
  for (const Record& r : summary) ++in_summary[r.opcode];
  EXPECT_EQ(in_summary[0x03], 2);
  EXPECT_EQ(in_summary[0x04], 2);
  EXPECT_EQ(in_summary[0x0B], 1);
  EXPECT_EQ(in_summary[0x0D], 1);
  EXPECT_EQ(in_summary[0x08], static_cast<int>(writer.chunk_count()));
  ASSERT_EQ(offsets.size(), 5u);
  for (const Record& o : offsets) {
    ASSERT_EQ(o.opcode, 0x0E);
    Cursor oc{f, o.content, o.content + o.length};
    const std::uint8_t group = oc.u8();
    const std::uint64_t start = oc.u64(), length = oc.u64();
    ASSERT_TRUE(oc.ok);
    std::vector<Record> members;
    ASSERT_TRUE(records(f, start, start + length, members));
    for (const Record& m : members) EXPECT_EQ(m.opcode, group);
    EXPECT_EQ(static_cast<int>(members.size()), in_summary[group]);
  }

  for (const Record& r : summary) {
    Cursor c{f, r.content, r.content + r.length};
    if (r.opcode == 0x0B) {  // statistics
      EXPECT_EQ(c.u64(), 20u);
      EXPECT_EQ(c.u16(), 2);
      EXPECT_EQ(c.u32(), 2u);
      EXPECT_EQ(c.u32(), 0u);
      EXPECT_EQ(c.u32(), 1u);
      EXPECT_EQ(c.u32(), writer.chunk_count());
      EXPECT_EQ(c.u64(), 1000u);
      EXPECT_EQ(c.u64(), 1190u);
      EXPECT_EQ(c.u32(), 2u * 10u);
      for (int k = 0; k < 2; ++k) {
        const std::uint16_t channel = c.u16();
        EXPECT_EQ(c.u64(), sent[channel]);
      }
      EXPECT_TRUE(c.ok);
      EXPECT_EQ(c.at, r.content + r.length);
    } else if (r.opcode == 0x0D) {  // metadata index
      EXPECT_EQ(c.u64(), metadata_offset);
      EXPECT_EQ(c.u64(), metadata_length);
      EXPECT_EQ(c.str(), "time");
    } else if (r.opcode == 0x08) {  // chunk index
      c.u64();
      c.u64();
      const std::uint64_t offset = c.u64(), length = c.u64();
      ASSERT_TRUE(chunk_offsets.count(offset));
      EXPECT_EQ(chunk_offsets[offset], length);
      const std::uint32_t map_length = c.u32();
      std::uint64_t first_index = 0, last_end = 0;
      for (std::uint32_t k = 0; k < map_length / 10; ++k) {
        c.u16();
        const std::uint64_t at = c.u64();
        EXPECT_TRUE(message_index_at.count(at)) << "message index offset " << at;
        if (k == 0) first_index = at;
        last_end = at;
      }
      const std::uint64_t index_length = c.u64();
      EXPECT_EQ(first_index, offset + length) << "message indexes follow their chunk";
      EXPECT_GT(first_index + index_length, last_end);
      EXPECT_EQ(c.str(), "");
      EXPECT_EQ(c.u64(), c.u64());  // compressed = uncompressed
      EXPECT_TRUE(c.ok);
    }
  }
}

TEST(McapWriter, WithoutCloseOnlyThePartFileExists) {
  const std::string path = temp_path("unfinished.mcap");
  {
    mcap::Writer writer(path);
    const std::uint16_t channel =
        writer.add_channel(writer.add_schema("s", "omgidl", "x"), "t", "cdr");
    const std::uint8_t byte = 7;
    for (std::uint32_t i = 0; i < 100; ++i) writer.write(channel, i, i, i, &byte, 1);
  }  // destroyed, as when the recorder is killed: never renamed
  EXPECT_FALSE(fs::exists(path));
  ASSERT_TRUE(fs::exists(path + ".part"));
  const Bytes f = read_file(path + ".part");
  ASSERT_GE(f.size(), 8u);
  EXPECT_TRUE(std::equal(kMagic, kMagic + 8, f.begin()));
}

TEST(McapWriter, AFailedRenameLeavesThePartAndSaysWhy) {
  const std::string path = temp_path("blocked.mcap");
  fs::create_directories(path + "/occupied");  // rename onto a non-empty directory fails
  mcap::Writer writer(path);
  EXPECT_FALSE(writer.close());
  EXPECT_NE(writer.error().find("rename"), std::string::npos) << writer.error();
  EXPECT_TRUE(fs::is_directory(path));
  EXPECT_TRUE(fs::exists(path + ".part"));
  EXPECT_FALSE(writer.close());  // once only, same answer
  fs::remove_all(path);
}

TEST(McapWriter, AnUncreatableFileThrowsNamingIt) {
  try {
    mcap::Writer writer("/nonexistent-dir/run.mcap");
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-dir/run.mcap.part"), std::string::npos);
  }
}

TEST(McapWriter, AnEmptyRecordingIsStillAValidFile) {
  const std::string path = temp_path("empty.mcap");
  mcap::Writer writer(path);
  writer.add_channel(writer.add_schema("s", "omgidl", "x"), "t", "cdr");
  ASSERT_TRUE(writer.close()) << writer.error();
  const Bytes f = read_file(path);
  std::vector<Record> all;
  ASSERT_TRUE(records(f, 8, f.size() - 8, all));
  EXPECT_EQ(all.back().opcode, 0x02);
  for (const Record& r : all) EXPECT_NE(r.opcode, 0x06);
}

}  // namespace
}  // namespace pgpc
