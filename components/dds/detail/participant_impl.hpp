#pragma once
// Private to pgpc_dds: the Fast DDS entities behind a Participant.

#include <chrono>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>

#include "dds/detail/topic_descriptor.hpp"
#include "dds/participant.hpp"

namespace pgpc::dds::detail {

/// Follows discovery and authentication of remote participants (DDS Security only): logs each
/// refused one, and tells which were discovered but are still unauthenticated.
class AuthenticationWatch : public eprosima::fastdds::dds::DomainParticipantListener {
 public:
  void on_participant_discovery(eprosima::fastdds::dds::DomainParticipant* participant,
                                eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override;
  void onParticipantAuthentication(
      eprosima::fastdds::dds::DomainParticipant* participant,
      eprosima::fastrtps::rtps::ParticipantAuthenticationInfo&& info) override;
  std::vector<std::string> unauthenticated(const std::vector<std::string>& names,
                                           std::chrono::milliseconds after) const;

 private:
  struct Peer {
    std::string name;
    std::chrono::steady_clock::time_point discovered;
    bool settled = false;  // authenticated or refused
  };
  mutable std::mutex mutex_;
  std::map<eprosima::fastrtps::rtps::GuidPrefix_t, Peer> peers_;
  std::map<eprosima::fastrtps::rtps::GuidPrefix_t, bool> settled_early_;  // auth before discovery
};

struct ParticipantImpl {
  explicit ParticipantImpl(ParticipantOptions participant_options);
  ~ParticipantImpl();
  ParticipantImpl(const ParticipantImpl&) = delete;
  ParticipantImpl& operator=(const ParticipantImpl&) = delete;

  /// The topic of that descriptor, created (and its type registered) on first use.
  eprosima::fastdds::dds::Topic& topic(const TopicDescriptor& descriptor);

  /// The publisher / subscriber of one partition ("": the default partition, `publisher` and
  /// `subscriber`), created on first use.
  eprosima::fastdds::dds::Publisher& publisher_for(const std::string& partition);
  eprosima::fastdds::dds::Subscriber& subscriber_for(const std::string& partition);

  /// Context for error messages: "domain 7, profiles deploy/qos/profiles.xml".
  std::string where() const;

  ParticipantOptions options;
  /// Shared with the validating UDP transport(s), which count every datagram they receive.
  std::shared_ptr<RtpsCounters> rtps_counters = std::make_shared<RtpsCounters>();
  /// Set with security on; the participant's listener (outlives the participant).
  std::unique_ptr<AuthenticationWatch> authentication;
  eprosima::fastdds::dds::DomainParticipant* participant = nullptr;
  eprosima::fastdds::dds::Publisher* publisher = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber = nullptr;

 private:
  std::mutex topics_mutex_;
  std::map<std::string, eprosima::fastdds::dds::Topic*> topics_;
  std::mutex groups_mutex_;
  std::map<std::string, eprosima::fastdds::dds::Publisher*> publishers_;
  std::map<std::string, eprosima::fastdds::dds::Subscriber*> subscribers_;
};

}  // namespace pgpc::dds::detail
