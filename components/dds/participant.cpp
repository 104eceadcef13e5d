#include "dds/participant.hpp"

#include <memory>
#include <mutex>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>

#include <sys/stat.h>

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include "dds/detail/participant_impl.hpp"

namespace pgpc::dds {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

namespace {

constexpr std::uint32_t kMaxDomainId = 232;

std::mutex g_profiles_mutex;
std::set<std::string> g_loaded_profiles;

}  // namespace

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

  // The deployment's transport choice replaces whatever the profile says about transports.
  qos.transport().user_transports.clear();
  if (options.transport == Transport::kUdp) {
    qos.transport().use_builtin_transports = false;
    qos.transport().user_transports.push_back(
        std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>());
  } else {
    qos.transport().use_builtin_transports = true;  // UDPv4 + shared memory
  }

  participant = factory->create_participant(options.domain_id, qos);
  if (participant == nullptr) {
    throw std::runtime_error("cannot create the DDS participant (" + where() + ")");
  }
  publisher = participant->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  subscriber = participant->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (publisher == nullptr || subscriber == nullptr) {
    participant->delete_contained_entities();
    factory->delete_participant(participant);
    throw std::runtime_error("cannot create the DDS publisher/subscriber (" + where() + ")");
  }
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
  return "domain " + std::to_string(options.domain_id) + ", profiles " + options.qos_file +
         ", transport " + to_string(options.transport);
}

}  // namespace detail

Participant::Participant(ParticipantOptions options)
    : impl_(std::make_shared<detail::ParticipantImpl>(std::move(options))) {}

Participant::~Participant() = default;

const ParticipantOptions& Participant::options() const noexcept { return impl_->options; }

}  // namespace pgpc::dds
