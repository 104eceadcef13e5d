#pragma once
// What a non-template endpoint needs to know of a topic type: the topic name and a factory
// for its Fast DDS type support (generated XPubSubType). Forward declaration only, so public
// headers stay free of Fast DDS includes.

namespace eprosima::fastdds::dds {
class TopicDataType;
}  // namespace eprosima::fastdds::dds

namespace pgpc::dds::detail {

struct TopicDescriptor {
  const char* topic_name;
  /// Returns a new type support object; the participant takes ownership.
  eprosima::fastdds::dds::TopicDataType* (*make_type_support)();
};

}  // namespace pgpc::dds::detail
