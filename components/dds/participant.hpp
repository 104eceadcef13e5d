#pragma once
// One DomainParticipant per process, its QoS profiles file, its publisher and subscriber.
//
// Construction loads the XML profiles file explicitly and throws if Fast DDS rejects it
// (left to itself, Fast DDS only logs a broken file and runs with defaults). Writers and
// Readers keep the participant's internals alive (shared ownership), so the order in which
// a component destroys them does not matter.

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

namespace pgpc::dds {

namespace detail {
struct ParticipantImpl;
}  // namespace detail

/// How samples travel between processes.
enum class Transport {
  /// Fast DDS's built-in transports: shared memory between processes of one host, UDPv4 to
  /// others; data sharing as the profiles say (automatic by default).
  kShm,
  /// UDPv4 only, data sharing off on every endpoint (Fast DDS would otherwise switch data
  /// sharing on by itself for our bounded types on one host). For network namespaces, and
  /// hosts where /dev/shm leftovers of killed processes are not wanted.
  kUdp,
};

/// "shm" or "udp"; throws std::invalid_argument naming the accepted values otherwise.
Transport parse_transport(std::string_view name);
const char* to_string(Transport transport) noexcept;

struct ParticipantOptions {
  /// DDS domain id, 0..232 (the UDP port mapping ends there).
  std::uint32_t domain_id = 0;
  /// Fast DDS XML profiles file (deploy/qos/profiles.xml); required.
  std::string qos_file;
  /// Participant profile in that file (discovery, liveliness); empty: Fast DDS defaults.
  /// Its transport settings are replaced by `transport`.
  std::string participant_profile = "pgpc_participant";
  Transport transport = Transport::kShm;
  /// Participant name seen by discovery tools, e.g. the component name.
  std::string name = "pgpc";
};

class Participant {
 public:
  /// Throws std::runtime_error naming the file, profile or domain that failed.
  explicit Participant(ParticipantOptions options);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  const ParticipantOptions& options() const noexcept;

  /// For Writer and Reader.
  const std::shared_ptr<detail::ParticipantImpl>& impl() const noexcept { return impl_; }

 private:
  std::shared_ptr<detail::ParticipantImpl> impl_;
};

/// Loads a Fast DDS XML profiles file into the process (once per path; Participant does it
/// for its qos_file). Throws std::runtime_error if the file is missing or Fast DDS rejects it.
void load_qos_profiles(const std::string& path);

}  // namespace pgpc::dds
