#include "mcap_recording.hpp"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstring>
#include <mutex>
#include <thread>
#include <vector>

#include <fastdds/rtps/common/SerializedPayload.h>
#include <fastdds/dds/topic/TopicDataType.hpp>

#include "dds/topics.hpp"
#include "mcap/mcap_writer.hpp"
#include "mcap/topic_schemas.hpp"

namespace pgpc {
namespace {

using eprosima::fastdds::dds::TopicDataType;
using eprosima::fastrtps::rtps::SerializedPayload_t;

enum Topic : std::size_t {
  kReference,
  kDriveState,
  kGeneralizedForce,
  kDriveCommand,
  kStatus,
  kTopicCount
};

/// The generated schema of idl/<file>.idl (topic_schemas.hpp).
const mcap::IdlSchema& schema_of(const char* file) {
  for (const mcap::IdlSchema& s : mcap::kTopicSchemas) {
    if (std::strcmp(s.file, file) == 0) return s;
  }
  throw std::logic_error(std::string("no MCAP schema generated for idl/") + file + ".idl");
}

}  // namespace

struct McapRecording::Impl {
  /// One topic: its channel, its type support and the buffer its collector serialises into.
  struct Channel {
    std::unique_ptr<TopicDataType> type;
    SerializedPayload_t payload;
    std::uint16_t id = 0;
    std::uint32_t sequence = 0;
  };
  struct Slot {
    std::uint16_t channel = 0;
    std::uint32_t sequence = 0;
    std::uint64_t log_time = 0, publish_time = 0;
    std::size_t size = 0;
    std::vector<std::uint8_t> data;  ///< capacity: the largest type's serialised size
  };

  mcap::Writer writer;
  Channel channels[kTopicCount];
  std::vector<Slot> slots;
  std::mutex mutex;
  std::condition_variable ready;
  std::size_t head = 0, count = 0;  ///< next slot to fill; filled slots
  bool stopping = false;
  std::atomic<std::uint64_t> queued{0}, dropped{0};
  std::thread thread;
  bool finished = false, ok = false;

  Impl(const std::string& out_dir, std::size_t queue_slots, const Metadata& run)
      : writer(out_dir + "/run.mcap") {
    const struct {
      Topic topic;
      const char* file;
      const dds::detail::TopicDescriptor& descriptor;
    } topics[] = {
        {kReference, "reference", dds::TopicTraits<ReferenceWindow>::descriptor()},
        {kDriveState, "drive_state", dds::TopicTraits<DriveState>::descriptor()},
        {kGeneralizedForce, "generalized_force", dds::TopicTraits<GeneralizedForce>::descriptor()},
        {kDriveCommand, "drive_command", dds::TopicTraits<DriveCommand>::descriptor()},
        {kStatus, "component_status", dds::TopicTraits<ComponentStatus>::descriptor()},
    };
    std::size_t largest = 0;
    for (const auto& t : topics) {
      Channel& c = channels[t.topic];
      c.type.reset(t.descriptor.make_type_support());
      c.payload.reserve(c.type->m_typeSize);
      largest = std::max<std::size_t>(largest, c.type->m_typeSize);
      const mcap::IdlSchema& schema = schema_of(t.file);
      c.id = writer.add_channel(writer.add_schema(schema.name, "omgidl", schema.text),
                                t.descriptor.topic_name, "cdr");
    }
    Metadata time = run;
    time["clock"] = "CLOCK_MONOTONIC";
    time["time_unit"] = "ns";
    time["log_time"] = "when the recorder took the message from its DDS reader";
    time["publish_time"] =
        "the message's stamp_ns: when its writer wrote it (lockstep runs: a logical time)";
    writer.add_metadata("pgpc", time);
    slots.resize(std::max<std::size_t>(queue_slots, 1));
    for (Slot& s : slots) s.data.resize(largest);
    thread = std::thread([this] { drain(); });
  }

  ~Impl() { stop(); }

  void stop() {
    {
      std::lock_guard<std::mutex> lock(mutex);
      stopping = true;
    }
    ready.notify_all();
    if (thread.joinable()) thread.join();
  }

  template <typename T>
  bool record(Topic topic, const T& message, std::int64_t receive_ns) noexcept {
    Channel& c = channels[topic];
    c.payload.length = 0;
    c.payload.pos = 0;
    const std::uint32_t sequence = c.sequence++;
    bool serialized = false;
    try {
      serialized = c.type->serialize(const_cast<T*>(&message), &c.payload);
    } catch (...) {  // fastcdr throws on a value it cannot encode: drop it, never crash
      serialized = false;
    }
    if (!serialized || c.payload.length > slots.front().data.size()) {
      dropped.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    {
      std::lock_guard<std::mutex> lock(mutex);
      if (count == slots.size() || stopping) {
        dropped.fetch_add(1, std::memory_order_relaxed);
        return false;
      }
      Slot& s = slots[head];
      s.channel = c.id;
      s.sequence = sequence;
      s.log_time = static_cast<std::uint64_t>(std::max<std::int64_t>(receive_ns, 0));
      s.publish_time = static_cast<std::uint64_t>(std::max<std::int64_t>(message.stamp_ns(), 0));
      s.size = c.payload.length;
      std::memcpy(s.data.data(), c.payload.data, c.payload.length);
      head = (head + 1) % slots.size();
      ++count;
    }
    queued.fetch_add(1, std::memory_order_relaxed);
    ready.notify_one();
    return true;
  }

  /// The writer thread: the oldest filled slot (producers never touch it until it is freed)
  /// into the file, outside the lock.
  void drain() {
    for (;;) {
      std::size_t tail = 0;
      {
        std::unique_lock<std::mutex> lock(mutex);
        ready.wait(lock, [&] { return count > 0 || stopping; });
        if (count == 0) return;  // stopping and drained
        tail = (head + slots.size() - count) % slots.size();
      }
      const Slot& s = slots[tail];
      writer.write(s.channel, s.sequence, s.log_time, s.publish_time, s.data.data(), s.size);
      {
        std::lock_guard<std::mutex> lock(mutex);
        --count;
      }
    }
  }
};

McapRecording::McapRecording(const std::string& out_dir, std::size_t queue_slots,
                             const Metadata& run)
    : impl_(std::make_unique<Impl>(out_dir, queue_slots, run)) {}

McapRecording::~McapRecording() = default;

bool McapRecording::record(const ReferenceWindow& m, std::int64_t t) noexcept {
  return impl_->record(kReference, m, t);
}
bool McapRecording::record(const DriveState& m, std::int64_t t) noexcept {
  return impl_->record(kDriveState, m, t);
}
bool McapRecording::record(const GeneralizedForce& m, std::int64_t t) noexcept {
  return impl_->record(kGeneralizedForce, m, t);
}
bool McapRecording::record(const DriveCommand& m, std::int64_t t) noexcept {
  return impl_->record(kDriveCommand, m, t);
}
bool McapRecording::record(const ComponentStatus& m, std::int64_t t) noexcept {
  return impl_->record(kStatus, m, t);
}

bool McapRecording::finish() {
  if (impl_->finished) return impl_->ok;
  impl_->stop();  // drains the queue first
  impl_->finished = true;
  impl_->ok = impl_->writer.close();
  return impl_->ok;
}

std::uint64_t McapRecording::queued() const noexcept { return impl_->queued.load(); }
std::uint64_t McapRecording::dropped() const noexcept { return impl_->dropped.load(); }
std::uint64_t McapRecording::written() const noexcept { return impl_->writer.message_count(); }
std::uint32_t McapRecording::chunks() const noexcept { return impl_->writer.chunk_count(); }
const std::string& McapRecording::error() const noexcept { return impl_->writer.error(); }
std::string McapRecording::path() const { return impl_->writer.path(); }

}  // namespace pgpc
