// The QoS profiles file: clear errors for a missing or broken file, and the shipped profiles
// parse into the QoS that deploy/qos/QOS.md documents.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <functional>
#include <iterator>
#include <stdexcept>
#include <string>
#include <utility>

#include <fastrtps/xmlparser/XMLProfileManager.h>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>

#include "dds/participant.hpp"
#include "dds/topics.hpp"
#include "dds/writer.hpp"
#include "dds_test_support.hpp"

namespace pgpc::dds {
namespace {

namespace fdds = eprosima::fastdds::dds;
using ::testing::HasSubstr;

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no exception)";
}

TEST(DdsProfiles, MissingFileThrowsNamingThePath) {
  const std::string path = "/nonexistent/pgpc/profiles.xml";
  const std::string what = message_of([&] {
    ParticipantOptions options = test_support::test_options(109, Transport::kShm, "profiles");
    options.qos_file = path;
    Participant participant(options);
  });
  EXPECT_THAT(what, HasSubstr(path));
  EXPECT_THAT(what, HasSubstr("no such file"));
}

TEST(DdsProfiles, MalformedFileThrowsNamingThePath) {
  const std::string path = ::testing::TempDir() + "pgpc_broken_profiles.xml";
  {
    std::ofstream out(path);
    out << "<?xml version=\"1.0\"?>\n<dds><profiles><data_writer profile_name=\"x\">\n";
  }
  const std::string what = message_of([&] {
    ParticipantOptions options = test_support::test_options(109, Transport::kShm, "profiles");
    options.qos_file = path;
    Participant participant(options);
  });
  std::remove(path.c_str());
  EXPECT_THAT(what, HasSubstr(path));
  EXPECT_THAT(what, HasSubstr("rejected"));
}

TEST(DdsProfiles, UnknownProfileNamesAreErrorsNamingTheProfile) {
  EXPECT_THAT(message_of([] {
                ParticipantOptions options = test_support::test_options(109, Transport::kShm, "p");
                options.participant_profile = "no_such_participant";
                Participant participant(options);
              }),
              HasSubstr("no_such_participant"));
  EXPECT_THAT(
      message_of([] {
        Participant participant(test_support::test_options(109, Transport::kShm, "profiles"));
        Writer<DriveCommand> writer(participant, "no_such_writer_profile");
      }),
      HasSubstr("no_such_writer_profile"));
}

TEST(DdsProfiles, TransportNamesAreShmAndUdpOnly) {
  EXPECT_EQ(parse_transport("shm"), Transport::kShm);
  EXPECT_EQ(parse_transport("udp"), Transport::kUdp);
  EXPECT_THAT(message_of([] { parse_transport("tcp"); }), HasSubstr("\"tcp\""));
}

// Fast DDS ignores some misspelt XML elements with only a log line: check what it parsed.
class ShippedProfiles : public ::testing::Test {
 protected:
  void SetUp() override {
    load_qos_profiles(PGPC_QOS_FILE);
    participant_ = fdds::DomainParticipantFactory::get_instance()->create_participant(
        109, fdds::PARTICIPANT_QOS_DEFAULT);
    ASSERT_NE(participant_, nullptr);
    publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  }
  void TearDown() override {
    participant_->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }
  fdds::DataWriterQos writer_qos(const std::string& profile) {
    fdds::DataWriterQos qos;
    EXPECT_EQ(publisher_->get_datawriter_qos_from_profile(profile, qos),
              eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
        << profile;
    return qos;
  }
  fdds::DataReaderQos reader_qos(const std::string& profile) {
    fdds::DataReaderQos qos;
    EXPECT_EQ(subscriber_->get_datareader_qos_from_profile(profile, qos),
              eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
        << profile;
    return qos;
  }

  fdds::DomainParticipant* participant_ = nullptr;
  fdds::Publisher* publisher_ = nullptr;
  fdds::Subscriber* subscriber_ = nullptr;
};

TEST_F(ShippedProfiles, LoopTopicsAreReliableVolatileKeepLastAndCommandsKeepAll) {
  for (const std::string topic : {"drive_state", "generalized_force", "drive_command"}) {
    SCOPED_TRACE(topic);
    const fdds::DataWriterQos w = writer_qos("pgpc_" + topic + "_writer");
    EXPECT_EQ(w.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
    EXPECT_EQ(w.durability().kind, fdds::VOLATILE_DURABILITY_QOS);
    // 16 kept for a reader that lags (the recorder; QOS.md says why not 1 under security).
    EXPECT_EQ(w.history().kind, fdds::KEEP_LAST_HISTORY_QOS);
    EXPECT_EQ(w.history().depth, 16);
    EXPECT_EQ(w.endpoint().history_memory_policy,
              eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE);
    EXPECT_EQ(w.resource_limits().max_samples, 16);
    // A lost datagram is repaired within one sample: 2 ms heartbeat, NACKs answered at once.
    EXPECT_EQ(w.reliable_writer_qos().times.heartbeatPeriod, eprosima::fastrtps::Duration_t(0.002));
    EXPECT_EQ(w.reliable_writer_qos().times.nackResponseDelay, eprosima::fastrtps::Duration_t(0.0));

    const fdds::DataReaderQos r = reader_qos("pgpc_" + topic + "_reader");
    EXPECT_EQ(r.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
    EXPECT_EQ(r.durability().kind, fdds::VOLATILE_DURABILITY_QOS);
    if (topic == "drive_command") {
      // Commands cannot be displaced: every unread one is kept until the consumer takes it.
      EXPECT_EQ(r.history().kind, fdds::KEEP_ALL_HISTORY_QOS);
      EXPECT_EQ(r.resource_limits().max_samples, 8);
    } else {
      EXPECT_EQ(r.history().kind, fdds::KEEP_LAST_HISTORY_QOS);
      EXPECT_EQ(r.history().depth, 1);
    }
    EXPECT_EQ(r.endpoint().history_memory_policy,
              eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE);
  }
}

TEST_F(ShippedProfiles, ReferenceKeepsAFewAndLockstepKeepsAll) {
  EXPECT_EQ(writer_qos("pgpc_reference_writer").history().depth, 8);
  EXPECT_EQ(reader_qos("pgpc_reference_reader").history().depth, 8);
  constexpr TopicProfiles kLockstep =
      TopicTraits<ReferenceWindow>::profile(pgpc::TimingMode::kLockstep);
  const fdds::DataWriterQos w = writer_qos(kLockstep.writer);
  EXPECT_EQ(w.history().kind, fdds::KEEP_ALL_HISTORY_QOS);
  EXPECT_EQ(w.resource_limits().max_samples, 64);
  const fdds::DataReaderQos r = reader_qos(kLockstep.reader);
  EXPECT_EQ(r.history().kind, fdds::KEEP_ALL_HISTORY_QOS);
  EXPECT_EQ(r.resource_limits().max_samples, 64);
}

TEST_F(ShippedProfiles, ReliableLoopWritersSendHeartbeatsOnlyAtTheirPeriod) {
  // A heartbeat piggybacked on a DATA asks every reader for an ACKNACK at once: two more
  // messages per sample and reader, each protected under DDS Security (QOS.md).
  for (const std::string topic : {"drive_state", "generalized_force", "drive_command"}) {
    SCOPED_TRACE(topic);
    EXPECT_TRUE(
        writer_qos("pgpc_" + topic + "_writer").reliable_writer_qos().disable_heartbeat_piggyback);
  }
  for (const std::string topic :
       {"reference", "drive_state", "generalized_force", "drive_command"}) {
    SCOPED_TRACE(topic);
    EXPECT_TRUE(writer_qos("pgpc_" + topic + "_lockstep_writer")
                    .reliable_writer_qos()
                    .disable_heartbeat_piggyback);
  }
  // The realtime reference keeps it: at Ts = 1 ms a lost window is asked for with the next one,
  // not at the 2 ms heartbeat; and the status, so a lost FAULT or STOPPED is asked for at once.
  EXPECT_FALSE(
      writer_qos("pgpc_reference_writer").reliable_writer_qos().disable_heartbeat_piggyback);
  EXPECT_FALSE(writer_qos("pgpc_status_writer").reliable_writer_qos().disable_heartbeat_piggyback);
}

// The shipped governance (deploy/security/governance.xml.in, next to the QoS folder): the
// payload is left to the submessage encryption, so that and every other level must stay ENCRYPT;
// with the submessages only signed, the payloads would cross the wire readable.
TEST(ShippedGovernance, EncryptsDiscoveryLivelinessRtpsMessagesAndSubmessages) {
  const std::string qos = PGPC_QOS_FILE;
  const std::string path = qos.substr(0, qos.rfind("/qos/")) + "/security/governance.xml.in";
  std::ifstream in(path);
  ASSERT_TRUE(in) << "cannot read " << path;
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const char* kind : {"discovery_protection_kind", "liveliness_protection_kind",
                           "rtps_protection_kind", "metadata_protection_kind"}) {
    SCOPED_TRACE(kind);
    const std::string open = std::string("<") + kind + ">";
    std::size_t at = text.find(open);
    ASSERT_NE(at, std::string::npos);
    for (; at != std::string::npos; at = text.find(open, at + 1)) {
      EXPECT_EQ(text.compare(at + open.size(), 7, "ENCRYPT"), 0)
          << text.substr(at, open.size() + 16);
    }
  }
  EXPECT_NE(text.find("<allow_unauthenticated_participants>false<"), std::string::npos);
  EXPECT_NE(text.find("<enable_read_access_control>true<"), std::string::npos);
  EXPECT_NE(text.find("<enable_write_access_control>true<"), std::string::npos);
}

TEST_F(ShippedProfiles, StatusIsTransientLocalSoALateLauncherSeesTheState) {
  const fdds::DataWriterQos w = writer_qos("pgpc_status_writer");
  EXPECT_EQ(w.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(w.durability().kind, fdds::TRANSIENT_LOCAL_DURABILITY_QOS);
  EXPECT_EQ(w.history().depth, 1);
  const fdds::DataReaderQos r = reader_qos("pgpc_status_reader");
  EXPECT_EQ(r.durability().kind, fdds::TRANSIENT_LOCAL_DURABILITY_QOS);
  EXPECT_EQ(r.history().depth, 4);
  EXPECT_EQ(r.resource_limits().max_instances, 32);
}

// Every profile TopicTraits<T>::profile() names, in both timing modes: in the file (writer_qos
// and reader_qos fail the test otherwise). Data sharing AUTOMATIC for the plain sample-bound
// topics, with every writer's pool 65 samples beyond its history (a data-sharing reader reads
// the sample in the writer's pool when it takes it: the pool must also hold what the deepest
// reader, the recorder's 64, keeps; QOS.md); OFF for pgpc/status.
TEST_F(ShippedProfiles, DataSharingIsAutomaticForThePlainTopicsWithRoomForTheReadersHistories) {
  const auto check = [this](auto traits, fdds::DataSharingKind expected) {
    using Traits = decltype(traits);
    for (const pgpc::TimingMode mode : {pgpc::TimingMode::kLockstep, pgpc::TimingMode::kRealtime}) {
      const pgpc::dds::TopicProfiles p = Traits::profile(mode);
      SCOPED_TRACE(std::string(Traits::kTopic) + ": " + p.writer + ", " + p.reader);
      const fdds::DataWriterQos w = writer_qos(p.writer);
      EXPECT_EQ(w.data_sharing().kind(), expected);
      EXPECT_EQ(reader_qos(p.reader).data_sharing().kind(), expected);
      if (expected != fdds::OFF) {
        EXPECT_EQ(w.resource_limits().extra_samples, 65);
      }
    }
  };
  check(pgpc::dds::TopicTraits<ReferenceWindow>{}, fdds::AUTO);
  check(pgpc::dds::TopicTraits<DriveState>{}, fdds::AUTO);
  check(pgpc::dds::TopicTraits<GeneralizedForce>{}, fdds::AUTO);
  check(pgpc::dds::TopicTraits<DriveCommand>{}, fdds::AUTO);
  check(pgpc::dds::TopicTraits<ComponentStatus>{}, fdds::OFF);
  EXPECT_EQ(reader_qos(pgpc::dds::kRecorderReaderProfile).data_sharing().kind(), fdds::AUTO);
  EXPECT_EQ(reader_qos(pgpc::dds::kRecorderReaderProfile).resource_limits().max_samples, 64);
}

TEST_F(ShippedProfiles, IntraprocessDeliveryIsOff) {
  EXPECT_EQ(
      eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings().intraprocess_delivery,
      eprosima::fastrtps::INTRAPROCESS_OFF);
}

TEST_F(ShippedProfiles, ParticipantProfileShortensTheLease) {
  fdds::DomainParticipantQos qos;
  ASSERT_EQ(fdds::DomainParticipantFactory::get_instance()->get_participant_qos_from_profile(
                "pgpc_participant", qos),
            eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK);
  EXPECT_EQ(qos.wire_protocol().builtin.discovery_config.leaseDuration,
            eprosima::fastrtps::Duration_t(5, 0));
  EXPECT_EQ(qos.wire_protocol().builtin.discovery_config.leaseDuration_announcementperiod,
            eprosima::fastrtps::Duration_t(1, 0));
}

}  // namespace
}  // namespace pgpc::dds
