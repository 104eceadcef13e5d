#pragma once
// One DomainParticipant per process, its QoS profiles file, its publisher and subscriber.
//
// Construction loads the XML profiles file explicitly and throws if Fast DDS rejects it
// (left to itself, Fast DDS only logs a broken file and runs with defaults). Writers and
// Readers keep the participant's internals alive (shared ownership), so the order in which
// a component destroys them does not matter.

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "dds/rtps_counters.hpp"
#include "dds/rtps_validator.hpp"

namespace pgpc::dds {

namespace detail {
struct ParticipantImpl;
}  // namespace detail

/// How samples travel between processes. Every UDP datagram received is checked by the RTPS
/// validator first (validating_transport.hpp: malformed ones are dropped and counted); shared
/// memory is not (Fast DDS needs its own SHM descriptor type, and does not parse the statistics
/// submessage of SHM messages).
enum class Transport {
  /// Shared memory between processes of one host plus UDPv4 on `interfaces` (what Fast DDS's
  /// built-in transports are, built by hand so UDP can be validated and kept to those
  /// interfaces); data sharing as the profiles say (AUTOMATIC for the plain loop topics:
  /// writers lend from a shared-memory segment the readers of this host read; README.md).
  kShm,
  /// UDPv4 only, data sharing off on every endpoint (Fast DDS would otherwise switch data
  /// sharing on by itself for our bounded types on one host). For network namespaces, and
  /// hosts where /dev/shm leftovers of killed processes are not wanted.
  kUdp,
};

/// "shm" or "udp"; throws std::invalid_argument naming the accepted values otherwise.
Transport parse_transport(std::string_view name);
const char* to_string(Transport transport) noexcept;

/// DDS Security with Fast DDS's builtin plugins (PKI-DH authentication, Access-Permissions,
/// AES-GCM-GMAC crypto): the files of one participant's identity and permissions, absolute
/// paths. deploy/security/make_security makes them; security_files() names them.
struct SecurityFiles {
  std::string identity_ca;           ///< identity CA certificate (PEM)
  std::string identity_certificate;  ///< this participant's certificate (PEM), from that CA
  std::string private_key;           ///< its private key (PEM)
  std::string permissions_ca;        ///< permissions CA certificate (PEM)
  std::string governance;            ///< domain governance, S/MIME signed by the permissions CA
  std::string permissions;           ///< this participant's permissions, S/MIME signed
};

/// The files of `component` in a directory made by deploy/security/make_security:
/// identity_ca.cert.pem, <component>.cert.pem, <component>.key.pem, permissions_ca.cert.pem,
/// governance.p7s, <component>.permissions.p7s.
SecurityFiles security_files(const std::string& dir, const std::string& component);

/// Throws std::runtime_error naming the first of `files` that is missing or not a readable
/// regular file (and how to make them).
void check_security_files(const SecurityFiles& files);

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
  /// The local IPv4 addresses UDP binds to, joins multicast on and announces (Fast DDS's
  /// interface whitelist); empty: every interface. Default loopback: a simulation stays on this
  /// host and nothing on another interface reaches it. At least one must be an address of this
  /// host, else the constructor throws (Fast DDS would log and bind to nothing).
  std::vector<std::string> interfaces = {"127.0.0.1"};
  /// Bounds the RTPS validator applies to every UDP datagram (rtps_validator.hpp).
  RtpsLimits rtps_limits;
  /// DDS Security on with these files; empty: off (no authentication, nothing encrypted).
  /// With it on, data sharing is off on every endpoint (Fast DDS refuses it under
  /// protection): samples go as protected RTPS over UDP, on loopback with kShm (which then
  /// leaves SHM out: participant.cpp says why); writers still lend from their own pool.
  std::optional<SecurityFiles> security;
  /// Discovery: kMulticast (simple discovery, Fast DDS's default), kServer (a client of the
  /// Fast DDS Discovery Server at discovery_server "IP:PORT", server id 0, the GUID prefix
  /// `fastdds discovery -i 0` uses) or kPeers (simple discovery announced to the unicast
  /// discovery_peers, each an IPv4 address, on the domain's well-known ports).
  enum class Discovery { kMulticast, kServer, kPeers };
  Discovery discovery = Discovery::kMulticast;
  std::string discovery_server;
  std::vector<std::string> discovery_peers;
};

class Participant {
 public:
  /// Throws std::runtime_error naming the file, profile or domain that failed.
  explicit Participant(ParticipantOptions options);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  const ParticipantOptions& options() const noexcept;
  bool secure() const noexcept { return options().security.has_value(); }
  /// The UDP datagrams received so far, by validator verdict (accepted and dropped).
  RtpsCounts rtps_counts() const noexcept;
  /// DDS Security: the names of the remote participants among `names` that this one
  /// discovered at least `after` ago and has not authenticated (nor refused) since. Fast DDS
  /// 2.9.1 now and then leaves the handshake of a pair of participants that discover each
  /// other at start-up stalled for good (seen in about 1 of 10 runs of 5 processes under
  /// load: neither side ever reports the other authenticated, so their endpoints never
  /// match); a caller can fail fast instead of waiting out its start-up timeout. Empty without
  /// security.
  std::vector<std::string> unauthenticated_peers(const std::vector<std::string>& names,
                                                 std::chrono::milliseconds after) const;

  /// For Writer and Reader.
  const std::shared_ptr<detail::ParticipantImpl>& impl() const noexcept { return impl_; }

 private:
  std::shared_ptr<detail::ParticipantImpl> impl_;
};

/// Loads a Fast DDS XML profiles file into the process (once per path; Participant does it
/// for its qos_file). Throws std::runtime_error if the file is missing or Fast DDS rejects it.
void load_qos_profiles(const std::string& path);

}  // namespace pgpc::dds
