#include "dds/participant.hpp"

#include <algorithm>
#include <cstring>
#include <memory>
#include <mutex>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <netinet/in.h>
#include <sys/stat.h>
#include <unistd.h>

#include <fastdds/rtps/attributes/ServerAttributes.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/log/Log.hpp>
#include <fastdds/dds/publisher/qos/PublisherQos.hpp>
#include <fastdds/dds/subscriber/qos/SubscriberQos.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include "dds/crypto_cache.hpp"
#include "dds/detail/participant_impl.hpp"
#include "dds/log.hpp"
#include "dds/validating_transport.hpp"

namespace pgpc::dds {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

namespace {

constexpr std::uint32_t kMaxDomainId = 232;

std::mutex g_profiles_mutex;
std::set<std::string> g_loaded_profiles;

/// The IPv4 addresses of this host's interfaces, dotted ("127.0.0.1", ...).
std::vector<std::string> local_ipv4_addresses() {
  std::vector<std::string> addresses;
  ifaddrs* list = nullptr;
  if (::getifaddrs(&list) != 0) return addresses;
  for (const ifaddrs* i = list; i != nullptr; i = i->ifa_next) {
    if (i->ifa_addr == nullptr || i->ifa_addr->sa_family != AF_INET) continue;
    char text[INET_ADDRSTRLEN] = {};
    sockaddr_in address{};
    std::memcpy(&address, i->ifa_addr, sizeof address);
    if (::inet_ntop(AF_INET, &address.sin_addr, text, sizeof text) != nullptr) {
      addresses.emplace_back(text);
    }
  }
  ::freeifaddrs(list);
  return addresses;
}

/// Whether a shm deployment leaves SHM out and keeps to UDP: under DDS Security (below, where the
/// transports are built).
bool shm_left_out(const ParticipantOptions& options) {
  return options.transport == Transport::kShm && options.security.has_value();
}

/// Throws unless every entry is a dotted IPv4 address and at least one is this host's (Fast DDS
/// matches the whitelist against the host's addresses and, finding none, binds to nothing).
void check_interfaces(const std::vector<std::string>& interfaces) {
  if (interfaces.empty()) return;
  const std::vector<std::string> local = local_ipv4_addresses();
  std::string list;
  bool any_local = false;
  for (const std::string& name : interfaces) {
    in_addr parsed{};
    if (::inet_pton(AF_INET, name.c_str(), &parsed) != 1) {
      throw std::runtime_error("UDP interfaces: \"" + name +
                               "\" is not an IPv4 address (Fast DDS 2.9 whitelists addresses)");
    }
    any_local = any_local || std::find(local.begin(), local.end(), name) != local.end();
    list += (list.empty() ? "" : ", ") + name;
  }
  if (!any_local) {
    throw std::runtime_error("UDP interfaces: none of " + list + " is an address of this host");
  }
}

/// A file:// URI of an absolute path (what Fast DDS's security properties take).
std::string file_uri(const std::string& path) { return "file://" + path; }

/// `fastdds discovery -i 0`'s GUID prefix: Fast DDS 2.9's well-known prefix of server 0.
constexpr const char* kDiscoveryServerPrefix = "44.53.00.5f.45.50.52.4f.53.49.4d.41";

eprosima::fastrtps::rtps::Locator_t udp_locator(const std::string& address, std::uint32_t port) {
  eprosima::fastrtps::rtps::Locator_t locator;
  locator.kind = LOCATOR_KIND_UDPv4;
  eprosima::fastrtps::rtps::IPLocator::setIPv4(locator, address);
  locator.port = port;
  return locator;
}

/// Initial peers with port 0: Fast DDS tries this many participant ids on each peer.
constexpr std::uint32_t kPeerParticipantIds = 12;

/// The deployment's discovery mode into the participant's QoS (see ParticipantOptions).
void configure_discovery(const ParticipantOptions& options, fdds::DomainParticipantQos& qos) {
  namespace rtps = eprosima::fastrtps::rtps;
  auto& builtin = qos.wire_protocol().builtin;
  if (options.discovery == ParticipantOptions::Discovery::kServer) {
    const auto colon = options.discovery_server.rfind(':');
    if (colon == std::string::npos) {
      throw std::runtime_error("discovery server: expected IP:PORT, got \"" +
                               options.discovery_server + "\"");
    }
    rtps::RemoteServerAttributes server;
    server.ReadguidPrefix(kDiscoveryServerPrefix);
    server.metatrafficUnicastLocatorList.push_back(udp_locator(
        options.discovery_server.substr(0, colon),
        static_cast<std::uint32_t>(std::stoul(options.discovery_server.substr(colon + 1)))));
    builtin.discovery_config.discoveryProtocol = rtps::DiscoveryProtocol_t::CLIENT;
    builtin.discovery_config.m_DiscoveryServers.push_back(server);
  } else if (options.discovery == ParticipantOptions::Discovery::kPeers) {
    // The well-known SPDP unicast ports of the domain (RTPS 9.6.1.1: PB + DG d + d1 + PG p)
    // for the first participants of each peer: port 0 lets Fast DDS try
    // maxInitialPeersRange participant ids there.
    // Announcements go to them whether or not multicast reaches anyone (a network without it).
    for (const std::string& peer : options.discovery_peers) {
      builtin.initialPeersList.push_back(udp_locator(peer, 0));
    }
    builtin.avoid_builtin_multicast = true;
  }
}

}  // namespace

SecurityFiles security_files(const std::string& dir, const std::string& component) {
  const std::string d = dir.empty() || dir.back() == '/' ? dir : dir + "/";
  SecurityFiles f;
  f.identity_ca = d + "identity_ca.cert.pem";
  f.identity_certificate = d + component + ".cert.pem";
  f.private_key = d + component + ".key.pem";
  f.permissions_ca = d + "permissions_ca.cert.pem";
  f.governance = d + "governance.p7s";
  f.permissions = d + component + ".permissions.p7s";
  return f;
}

void check_security_files(const SecurityFiles& files) {
  const std::pair<const char*, const std::string*> named[] = {
      {"identity CA certificate", &files.identity_ca},
      {"identity certificate", &files.identity_certificate},
      {"private key", &files.private_key},
      {"permissions CA certificate", &files.permissions_ca},
      {"governance", &files.governance},
      {"permissions", &files.permissions}};
  for (const auto& [what, path] : named) {
    struct stat info {};
    const bool exists = !path->empty() && ::stat(path->c_str(), &info) == 0;
    std::string problem;
    if (path->empty()) {
      problem = "no file given";
    } else if (!exists) {
      problem = "no such file";
    } else if (!S_ISREG(info.st_mode)) {
      problem = "not a regular file";
    } else if (::access(path->c_str(), R_OK) != 0) {
      problem = "not readable";
    }
    if (!problem.empty()) {
      throw std::runtime_error("DDS Security: " + std::string(what) + " " + *path + ": " + problem +
                               " (deploy/security/make_security DIR makes the files of a "
                               "deployment)");
    }
    if (path->front() != '/') {
      throw std::runtime_error("DDS Security: " + std::string(what) + " " + *path +
                               ": must be an absolute path");
    }
  }
}

Transport parse_transport(std::string_view name) {
  if (name == "shm") return Transport::kShm;
  if (name == "udp") return Transport::kUdp;
  throw std::invalid_argument("transport: must be \"shm\" or \"udp\", got \"" + std::string(name) +
                              "\"");
}

const char* to_string(Transport transport) noexcept {
  return transport == Transport::kUdp ? "udp" : "shm";
}

void load_qos_profiles(const std::string& path) {
  std::lock_guard<std::mutex> lock(g_profiles_mutex);
  if (g_loaded_profiles.count(path) != 0) return;
  if (path.empty()) {
    throw std::runtime_error("QoS profiles: no XML profiles file given (--qos FILE)");
  }
  struct stat info {};
  if (::stat(path.c_str(), &info) != 0 || !S_ISREG(info.st_mode)) {
    throw std::runtime_error("QoS profiles " + path + ": no such file");
  }
  if (fdds::DomainParticipantFactory::get_instance()->load_XML_profiles_file(path) !=
      ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error("QoS profiles " + path +
                             ": Fast DDS rejected the file (not valid Fast DDS XML; its log "
                             "above says where)");
  }
  g_loaded_profiles.insert(path);
}

namespace detail {

ParticipantImpl::ParticipantImpl(ParticipantOptions participant_options)
    : options(std::move(participant_options)) {
  if (options.domain_id > kMaxDomainId) {
    throw std::runtime_error("DDS domain id must be 0.." + std::to_string(kMaxDomainId) + ", got " +
                             std::to_string(options.domain_id));
  }
  load_qos_profiles(options.qos_file);

  auto* factory = fdds::DomainParticipantFactory::get_instance();
  fdds::DomainParticipantQos qos = factory->get_default_participant_qos();
  if (!options.participant_profile.empty() &&
      factory->get_participant_qos_from_profile(options.participant_profile, qos) !=
          ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error("QoS profiles " + options.qos_file + ": no participant profile \"" +
                             options.participant_profile + "\"");
  }
  qos.name(options.name);
  if (options.security) {
    // The builtin plugins (compiled into Debian's Fast DDS): authentication by certificate,
    // access control by the signed governance and permissions, AES-GCM crypto.
    const SecurityFiles& files = *options.security;
    check_security_files(files);
    auto& properties = qos.properties().properties();
    const auto set = [&properties](const std::string& name, const std::string& value) {
      properties.emplace_back(name, value);
    };
    set("dds.sec.auth.plugin", "builtin.PKI-DH");
    set("dds.sec.auth.builtin.PKI-DH.identity_ca", file_uri(files.identity_ca));
    set("dds.sec.auth.builtin.PKI-DH.identity_certificate", file_uri(files.identity_certificate));
    set("dds.sec.auth.builtin.PKI-DH.private_key", file_uri(files.private_key));
    set("dds.sec.access.plugin", "builtin.Access-Permissions");
    set("dds.sec.access.builtin.Access-Permissions.permissions_ca", file_uri(files.permissions_ca));
    set("dds.sec.access.builtin.Access-Permissions.governance", file_uri(files.governance));
    set("dds.sec.access.builtin.Access-Permissions.permissions", file_uri(files.permissions));
    set("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
    if (!crypto_cache_counts().active) {
      log_warn(
          "DDS Security: the crypto cache is off (PGPC_CRYPTO_CACHE=0, or this executable does "
          "not export it): every protected message received derives its session keys again, "
          "about 5 us each (dds/crypto_cache.hpp)");
    }
  }

  // The deployment's transport choice replaces whatever the profile says about transports.
  // Built by hand rather than Fast DDS's built-in ones (UDPv4 on every interface + SHM), with
  // their settings: UDP validated (ValidatingTransport) and kept to `interfaces`; SHM as it is
  // (wrapped, the participant would not recognise it and would run without it).
  check_interfaces(options.interfaces);
  namespace rtps = eprosima::fastdds::rtps;
  auto& transport = qos.transport();
  auto udp = std::make_shared<rtps::UDPv4TransportDescriptor>();
  if (options.discovery == ParticipantOptions::Discovery::kPeers)
    udp->maxInitialPeersRange = kPeerParticipantIds;
  udp->sendBufferSize = transport.send_socket_buffer_size;
  udp->receiveBufferSize = transport.listen_socket_buffer_size;
  udp->interfaceWhiteList = options.interfaces;
  const std::uint32_t udp_max_message_size = udp->max_message_size();
  transport.use_builtin_transports = false;
  transport.user_transports.clear();
  transport.user_transports.push_back(std::make_shared<ValidatingTransportDescriptor>(
      std::move(udp), rtps_counters, options.rtps_limits));
  // Under DDS Security a shm deployment leaves SHM out and keeps to UDP on loopback: data
  // sharing is refused under protection, and then Fast DDS 2.9 sends every best-effort sample
  // over both transports (it selects a reader's SHM and UDP locators alike; probed: two SHM and
  // two UDP sends per DriveCommand with two readers), so every receiver decrypted it twice.
  // Reliable samples went over SHM only; lockstep showed no measurable difference over UDP
  // (deploy/README.md, "Transport").
  if (shm_left_out(options)) {
    log_info(
        "DDS Security: transport shm keeps to UDP on %s (data sharing is refused under "
        "protection, and SHM beside UDP made every best-effort sample arrive twice; "
        "deploy/README.md, \"Transport\")",
        options.interfaces.empty() ? "every interface" : options.interfaces.front().c_str());
  }
  if (options.transport == Transport::kShm && !shm_left_out(options)) {
    auto shm = std::make_shared<rtps::SharedMemTransportDescriptor>();
    // RTPSParticipantImpl's built-in SHM: twice the larger socket buffer (0: its 512 KiB
    // default), the UDP transport's maximum message size.
    shm->segment_size(
        2 * std::max(transport.send_socket_buffer_size, transport.listen_socket_buffer_size));
    shm->max_message_size(udp_max_message_size);
    transport.user_transports.push_back(std::move(shm));
  }

  configure_discovery(options, qos);
  if (options.security) authentication = std::make_unique<AuthenticationWatch>();
  participant = factory->create_participant(options.domain_id, qos, authentication.get(),
                                            fdds::StatusMask::none());
  if (participant == nullptr) {
    eprosima::fastdds::dds::Log::Flush();  // its reason, before ours
    throw std::runtime_error(
        "cannot create the DDS participant (" + where() + ")" +
        (options.security ? std::string("; DDS Security refused the identity, governance or "
                                        "permissions files (the Fast DDS log above says which; "
                                        "an expired certificate is renewed by running "
                                        "deploy/security/make_security again)")
                          : std::string()));
  }
  try {
    publisher = &publisher_for("");
    subscriber = &subscriber_for("");
  } catch (...) {
    participant->delete_contained_entities();
    factory->delete_participant(participant);
    throw;
  }
}

void AuthenticationWatch::on_participant_discovery(
    fdds::DomainParticipant*, eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) {
  using Info = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo;
  const auto& prefix = info.info.m_guid.guidPrefix;
  std::lock_guard<std::mutex> lock(mutex_);
  if (info.status == Info::DISCOVERED_PARTICIPANT) {
    // Only participants that offer an identity take part in authentication (one without
    // security is ignored by the secure ones, not a stalled handshake).
    if (peers_.count(prefix) != 0 || info.info.identity_token_.class_id().empty()) return;
    Peer peer{info.info.m_participantName.to_string(), std::chrono::steady_clock::now(), false};
    const auto early = settled_early_.find(prefix);
    if (early != settled_early_.end()) {
      peer.settled = true;
      settled_early_.erase(early);
    }
    peers_.emplace(prefix, std::move(peer));
  } else if (info.status == Info::REMOVED_PARTICIPANT || info.status == Info::DROPPED_PARTICIPANT) {
    peers_.erase(prefix);
  }
}

void AuthenticationWatch::onParticipantAuthentication(
    fdds::DomainParticipant*, eprosima::fastrtps::rtps::ParticipantAuthenticationInfo&& info) {
  using Info = eprosima::fastrtps::rtps::ParticipantAuthenticationInfo;
  std::string name = "(not yet discovered)";
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto found = peers_.find(info.guid.guidPrefix);
    if (found != peers_.end()) {
      found->second.settled = true;
      name = found->second.name;
    } else {
      settled_early_[info.guid.guidPrefix] = true;
    }
  }
  if (info.status == Info::UNAUTHORIZED_PARTICIPANT) {
    log_warn("DDS Security: refused participant \"%s\": its authentication failed", name.c_str());
  }
}

std::vector<std::string> AuthenticationWatch::unauthenticated(
    const std::vector<std::string>& names, std::chrono::milliseconds after) const {
  const auto now = std::chrono::steady_clock::now();
  std::vector<std::string> stalled;
  std::lock_guard<std::mutex> lock(mutex_);
  for (const auto& [prefix, peer] : peers_) {
    if (peer.settled || now - peer.discovered < after) continue;
    if (std::find(names.begin(), names.end(), peer.name) != names.end()) {
      stalled.push_back(peer.name);
    }
  }
  return stalled;
}

fdds::Publisher& ParticipantImpl::publisher_for(const std::string& partition) {
  std::lock_guard<std::mutex> lock(groups_mutex_);
  const auto found = publishers_.find(partition);
  if (found != publishers_.end()) return *found->second;
  fdds::PublisherQos qos = participant->get_default_publisher_qos();
  if (!partition.empty()) qos.partition().push_back(partition.c_str());
  fdds::Publisher* created = participant->create_publisher(qos);
  if (created == nullptr) {
    throw std::runtime_error("cannot create the DDS publisher of partition \"" + partition +
                             "\" (" + where() + ")");
  }
  publishers_.emplace(partition, created);
  return *created;
}

fdds::Subscriber& ParticipantImpl::subscriber_for(const std::string& partition) {
  std::lock_guard<std::mutex> lock(groups_mutex_);
  const auto found = subscribers_.find(partition);
  if (found != subscribers_.end()) return *found->second;
  fdds::SubscriberQos qos = participant->get_default_subscriber_qos();
  if (!partition.empty()) qos.partition().push_back(partition.c_str());
  fdds::Subscriber* created = participant->create_subscriber(qos);
  if (created == nullptr) {
    throw std::runtime_error("cannot create the DDS subscriber of partition \"" + partition +
                             "\" (" + where() + ")");
  }
  subscribers_.emplace(partition, created);
  return *created;
}

ParticipantImpl::~ParticipantImpl() {
  // Every Writer and Reader holds a shared_ptr to this, so they are gone already; this deletes
  // the topics, the publisher and the subscriber.
  participant->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(participant);
}

fdds::Topic& ParticipantImpl::topic(const TopicDescriptor& descriptor) {
  std::lock_guard<std::mutex> lock(topics_mutex_);
  const auto found = topics_.find(descriptor.topic_name);
  if (found != topics_.end()) return *found->second;

  fdds::TypeSupport type(descriptor.make_type_support());
  if (type.register_type(participant) != ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error("cannot register type " + type.get_type_name() + " (" + where() + ")");
  }
  fdds::Topic* topic = participant->create_topic(descriptor.topic_name, type.get_type_name(),
                                                 fdds::TOPIC_QOS_DEFAULT);
  if (topic == nullptr) {
    throw std::runtime_error(std::string("cannot create topic ") + descriptor.topic_name + " (" +
                             where() + ")");
  }
  topics_.emplace(descriptor.topic_name, topic);
  return *topic;
}

std::string ParticipantImpl::where() const {
  std::string udp;
  for (const std::string& address : options.interfaces) udp += (udp.empty() ? "" : ",") + address;
  return "domain " + std::to_string(options.domain_id) + ", profiles " + options.qos_file +
         ", transport " + to_string(options.transport) +
         (shm_left_out(options) ? std::string(" (UDP only under DDS Security)") : std::string()) +
         ", UDP on " + (udp.empty() ? std::string("every interface") : udp) +
         (options.security ? ", DDS Security with " + options.security->identity_certificate
                           : std::string(", DDS Security off"));
}

}  // namespace detail

Participant::Participant(ParticipantOptions options)
    : impl_(std::make_shared<detail::ParticipantImpl>(std::move(options))) {}

Participant::~Participant() = default;

const ParticipantOptions& Participant::options() const noexcept { return impl_->options; }

RtpsCounts Participant::rtps_counts() const noexcept { return impl_->rtps_counters->snapshot(); }

std::vector<std::string> Participant::unauthenticated_peers(const std::vector<std::string>& names,
                                                            std::chrono::milliseconds after) const {
  if (!impl_->authentication) return {};
  return impl_->authentication->unauthenticated(names, after);
}

}  // namespace pgpc::dds
