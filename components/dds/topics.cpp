#include "dds/topics.hpp"

#include "component_statusPubSubTypes.h"
#include "drive_commandPubSubTypes.h"
#include "drive_statePubSubTypes.h"
#include "generalized_forcePubSubTypes.h"
#include "referencePubSubTypes.h"

namespace pgpc::dds {
namespace {

template <typename PubSubType>
eprosima::fastdds::dds::TopicDataType* make() {
  return new PubSubType();
}

}  // namespace

const detail::TopicDescriptor& TopicTraits<ReferenceWindow>::descriptor() noexcept {
  static const detail::TopicDescriptor d{kTopic, &make<ReferenceWindowPubSubType>};
  return d;
}

const detail::TopicDescriptor& TopicTraits<DriveState>::descriptor() noexcept {
  static const detail::TopicDescriptor d{kTopic, &make<DriveStatePubSubType>};
  return d;
}

const detail::TopicDescriptor& TopicTraits<GeneralizedForce>::descriptor() noexcept {
  static const detail::TopicDescriptor d{kTopic, &make<GeneralizedForcePubSubType>};
  return d;
}

const detail::TopicDescriptor& TopicTraits<DriveCommand>::descriptor() noexcept {
  static const detail::TopicDescriptor d{kTopic, &make<DriveCommandPubSubType>};
  return d;
}

const detail::TopicDescriptor& TopicTraits<ComponentStatus>::descriptor() noexcept {
  static const detail::TopicDescriptor d{kTopic, &make<ComponentStatusPubSubType>};
  return d;
}

}  // namespace pgpc::dds
