<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS 2.9 QoS profiles of the pgpc stack; deploy/qos/QOS.md says why each value.
  Profile names are fixed in components/dds/topics.hpp (TopicTraits<T>::k*Profile).
  Loaded explicitly by pgpc::dds::Participant (a broken file is an error, not defaults).
  tests/integration/dds_profiles_test.cpp checks that Fast DDS parses what is written here.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <!-- Discovery and liveliness only: the deployment chooses the transport. -->
    <participant profile_name="pgpc_participant">
      <rtps>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>5</sec><nanosec>0</nanosec></leaseDuration>
            <leaseAnnouncement><sec>1</sec><nanosec>0</nanosec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <!-- pgpc/drive_state: sample-bound; 16 kept for a reader that lags (the recorder, QOS.md). -->
    <data_writer profile_name="pgpc_drive_state_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>16</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>16</max_samples_per_instance>
          <allocated_samples>16</allocated_samples>
          <!-- data sharing: the pool holds what the readers keep (QOS.md) -->
          <extra_samples>65</extra_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <!-- heartbeats only at heartbeatPeriod (QOS.md: no piggyback) -->
        <disable_heartbeat_piggyback>true</disable_heartbeat_piggyback>
        <reliability>
          <kind>RELIABLE</kind>
          <max_blocking_time><sec>0</sec><nanosec>50000000</nanosec></max_blocking_time>
        </reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>AUTOMATIC</kind></data_sharing>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
      <times>
        <!-- Realtime: a lost datagram must be repaired within one sample (Ts >= 1 ms), not
             after the 50 ms of a slow heartbeat: 2 ms heartbeat, NACKs answered at once. -->
        <heartbeatPeriod><sec>0</sec><nanosec>2000000</nanosec></heartbeatPeriod>
        <nackResponseDelay><sec>0</sec><nanosec>0</nanosec></nackResponseDelay>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>

    <!-- pgpc/drive_state: the consumer sees the newest unread sample, never a stale one. -->
    <data_reader profile_name="pgpc_drive_state_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>4</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>4</max_samples_per_instance>
          <allocated_samples>4</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>AUTOMATIC</kind></data_sharing>
      </qos>
      <times>
        <heartbeatResponseDelay><sec>0</sec><nanosec>0</nanosec></heartbeatResponseDelay>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- pgpc/generalized_force: sample-bound; 16 kept for a reader that lags (QOS.md). -->
    <data_writer profile_name="pgpc_generalized_force_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>16</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>16</max_samples_per_instance>
          <allocated_samples>16</allocated_samples>
          <!-- data sharing: the pool holds what the readers keep (QOS.md) -->
          <extra_samples>65</extra_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <!-- heartbeats only at heartbeatPeriod (QOS.md: no piggyback) -->
        <disable_heartbeat_piggyback>true</disable_heartbeat_piggyback>
        <reliability>
          <kind>RELIABLE</kind>
          <max_blocking_time><sec>0</sec><nanosec>50000000</nanosec></max_blocking_time>
        </reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>AUTOMATIC</kind></data_sharing>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
      <times>
        <!-- Realtime: a lost datagram must be repaired within one sample (Ts >= 1 ms), not
             after the 50 ms of a slow heartbeat: 2 ms heartbeat, NACKs answered at once. -->
        <heartbeatPeriod><sec>0</sec><nanosec>2000000</nanosec></heartbeatPeriod>
        <nackResponseDelay><sec>0</sec><nanosec>0</nanosec></nackResponseDelay>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>

    <!-- pgpc/generalized_force: the consumer sees the newest unread sample, never a stale one. -->
    <data_reader profile_name="pgpc_generalized_force_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>4</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>4</max_samples_per_instance>
          <allocated_samples>4</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>AUTOMATIC</kind></data_sharing>
      </qos>
      <times>
        <heartbeatResponseDelay><sec>0</sec><nanosec>0</nanosec></heartbeatResponseDelay>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- pgpc/drive_command: sample-bound; 16 kept for a reader that lags (QOS.md). -->
    <data_writer profile_name="pgpc_drive_command_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>16</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>16</max_samples_per_instance>
          <allocated_samples>16</allocated_samples>
          <!-- data sharing: the pool holds what the readers keep (QOS.md) -->
          <extra_samples>65</extra_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <!-- heartbeats only at heartbeatPeriod (QOS.md: no piggyback) -->
        <disable_heartbeat_piggyback>true</disable_heartbeat_piggyback>
        <reliability>
          <kind>RELIABLE</kind>
          <max_blocking_time><sec>0</sec><nanosec>50000000</nanosec></max_blocking_time>
        </reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>AUTOMATIC</kind></data_sharing>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
      <times>
        <!-- Realtime: a lost datagram must be repaired within one sample (Ts >= 1 ms), not
             after the 50 ms of a slow heartbeat: 2 ms heartbeat, NACKs answered at once. -->
        <heartbeatPeriod><sec>0</sec><nanosec>2000000</nanosec></heartbeatPeriod>
        <nackResponseDelay><sec>0</sec><nanosec>0</nanosec></nackResponseDelay>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>

    <!-- pgpc/drive_command: KEEP_ALL, up to 8 unread: no later sample (a junk one, a duplicate)
         can displace the genuine command of a sample before the plant or bridge takes it; the
         consumer takes them all and keeps the first valid one for its sample (QOS.md). -->
    <data_reader profile_name="pgpc_drive_command_reader">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>8</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>8</max_samples_per_instance>
          <allocated_samples>8</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>AUTOMATIC</kind></data_sharing>
      </qos>
      <times>
        <heartbeatResponseDelay><sec>0</sec><nanosec>0</nanosec></heartbeatResponseDelay>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- pgpc/reference, realtime: the planner writes one window per sample period. -->
    <data_writer profile_name="pgpc_reference_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>8</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>16</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>16</max_samples_per_instance>
          <allocated_samples>16</allocated_samples>
          <!-- data sharing: the pool holds what the readers keep (QOS.md) -->
          <extra_samples>65</extra_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
          <max_blocking_time><sec>0</sec><nanosec>50000000</nanosec></max_blocking_time>
        </reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>AUTOMATIC</kind></data_sharing>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
      <times>
        <!-- Realtime: a lost datagram must be repaired within one sample (Ts >= 1 ms), not
             after the 50 ms of a slow heartbeat: 2 ms heartbeat, NACKs answered at once. -->
        <heartbeatPeriod><sec>0</sec><nanosec>2000000</nanosec></heartbeatPeriod>
        <nackResponseDelay><sec>0</sec><nanosec>0</nanosec></nackResponseDelay>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>

    <!-- pgpc/reference, realtime: a few windows of slack for scheduling jitter. -->
    <data_reader profile_name="pgpc_reference_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>8</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>16</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>16</max_samples_per_instance>
          <allocated_samples>16</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>AUTOMATIC</kind></data_sharing>
      </qos>
      <times>
        <heartbeatResponseDelay><sec>0</sec><nanosec>0</nanosec></heartbeatResponseDelay>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- pgpc/reference, lockstep: KEEP_ALL; write() waits while the reader holds 64 unread. -->
    <data_writer profile_name="pgpc_reference_lockstep_writer">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>64</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>64</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
          <!-- data sharing: the pool holds what the readers keep (QOS.md) -->
          <extra_samples>65</extra_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <!-- heartbeats only at heartbeatPeriod (QOS.md: no piggyback) -->
        <disable_heartbeat_piggyback>true</disable_heartbeat_piggyback>
        <reliability>
          <kind>RELIABLE</kind>
          <max_blocking_time><sec>0</sec><nanosec>100000000</nanosec></max_blocking_time>
        </reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>AUTOMATIC</kind></data_sharing>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>5000000</nanosec></heartbeatPeriod>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>

    <!-- pgpc/reference, lockstep: KEEP_ALL, at most 64 unread windows. -->
    <data_reader profile_name="pgpc_reference_lockstep_reader">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>64</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>64</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>AUTOMATIC</kind></data_sharing>
      </qos>
      <times>
        <heartbeatResponseDelay><sec>0</sec><nanosec>0</nanosec></heartbeatResponseDelay>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- pgpc/drive_state, lockstep: KEEP_ALL, so the recorder gets every sample (QOS.md). -->
    <data_writer profile_name="pgpc_drive_state_lockstep_writer">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>64</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>64</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
          <!-- data sharing: the pool holds what the readers keep (QOS.md) -->
          <extra_samples>65</extra_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <!-- heartbeats only at heartbeatPeriod (QOS.md: no piggyback) -->
        <disable_heartbeat_piggyback>true</disable_heartbeat_piggyback>
        <reliability>
          <kind>RELIABLE</kind>
          <max_blocking_time><sec>0</sec><nanosec>100000000</nanosec></max_blocking_time>
        </reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>AUTOMATIC</kind></data_sharing>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>5000000</nanosec></heartbeatPeriod>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>

    <!-- pgpc/generalized_force, lockstep: KEEP_ALL, so the recorder gets every sample (QOS.md). -->
    <data_writer profile_name="pgpc_generalized_force_lockstep_writer">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>64</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>64</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
          <!-- data sharing: the pool holds what the readers keep (QOS.md) -->
          <extra_samples>65</extra_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <!-- heartbeats only at heartbeatPeriod (QOS.md: no piggyback) -->
        <disable_heartbeat_piggyback>true</disable_heartbeat_piggyback>
        <reliability>
          <kind>RELIABLE</kind>
          <max_blocking_time><sec>0</sec><nanosec>100000000</nanosec></max_blocking_time>
        </reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>AUTOMATIC</kind></data_sharing>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>5000000</nanosec></heartbeatPeriod>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>

    <!-- pgpc/drive_command, lockstep: KEEP_ALL, so the recorder gets every sample (QOS.md). -->
    <data_writer profile_name="pgpc_drive_command_lockstep_writer">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>64</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>64</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
          <!-- data sharing: the pool holds what the readers keep (QOS.md) -->
          <extra_samples>65</extra_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <!-- heartbeats only at heartbeatPeriod (QOS.md: no piggyback) -->
        <disable_heartbeat_piggyback>true</disable_heartbeat_piggyback>
        <reliability>
          <kind>RELIABLE</kind>
          <max_blocking_time><sec>0</sec><nanosec>100000000</nanosec></max_blocking_time>
        </reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>AUTOMATIC</kind></data_sharing>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>5000000</nanosec></heartbeatPeriod>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>

    <!-- The recorder's reader of the four loop topics: KEEP_ALL, up to 64 unread samples. -->
    <data_reader profile_name="pgpc_recorder_reader">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>64</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>64</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>AUTOMATIC</kind></data_sharing>
      </qos>
      <times>
        <heartbeatResponseDelay><sec>0</sec><nanosec>0</nanosec></heartbeatResponseDelay>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- Realtime, the three sample-bound topics of the loop (drive_state, generalized_force,
         drive_command) and the recorder's reader of them: BEST_EFFORT. Measured (QOS.md): a
         lost sample is a deadline miss either way (a repair comes after the sample's window),
         and reliability's heartbeats and acknowledgements on every sample cost more than they
         save: at Ts = 1 ms the loop's p50 fell from 420 to 330 us and its deadline misses from
         126-251 to 15-24 per 5701 samples (security off; on: 887 to 690-750 us, about 1000 to
         110). The sample numbers carry a loss as they carry lateness. The reference stays
         RELIABLE: windows go one sample ahead, so a repair is in time. -->
    <data_writer profile_name="pgpc_drive_state_realtime_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>16</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>16</max_samples_per_instance>
          <allocated_samples>16</allocated_samples>
          <!-- data sharing: the pool holds what the readers keep (QOS.md) -->
          <extra_samples>65</extra_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>AUTOMATIC</kind></data_sharing>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>

    <data_reader profile_name="pgpc_drive_state_realtime_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>4</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>4</max_samples_per_instance>
          <allocated_samples>4</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>AUTOMATIC</kind></data_sharing>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <data_writer profile_name="pgpc_generalized_force_realtime_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>16</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>16</max_samples_per_instance>
          <allocated_samples>16</allocated_samples>
          <!-- data sharing: the pool holds what the readers keep (QOS.md) -->
          <extra_samples>65</extra_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>AUTOMATIC</kind></data_sharing>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>

    <data_reader profile_name="pgpc_generalized_force_realtime_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>4</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>4</max_samples_per_instance>
          <allocated_samples>4</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>AUTOMATIC</kind></data_sharing>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <data_writer profile_name="pgpc_drive_command_realtime_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>16</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>16</max_samples_per_instance>
          <allocated_samples>16</allocated_samples>
          <!-- data sharing: the pool holds what the readers keep (QOS.md) -->
          <extra_samples>65</extra_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>AUTOMATIC</kind></data_sharing>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>

    <data_reader profile_name="pgpc_drive_command_realtime_reader">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>8</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>8</max_samples_per_instance>
          <allocated_samples>8</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>AUTOMATIC</kind></data_sharing>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <data_reader profile_name="pgpc_recorder_realtime_reader">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>64</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>64</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>AUTOMATIC</kind></data_sharing>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <!-- pgpc/status: the current state of one component (its instance), kept for late readers. -->
    <data_writer profile_name="pgpc_status_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>1</max_samples>
          <max_instances>1</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
          <allocated_samples>1</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
          <max_blocking_time><sec>0</sec><nanosec>100000000</nanosec></max_blocking_time>
        </reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>500000000</nanosec></heartbeatPeriod>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>

    <!-- pgpc/status: one instance per component, its last few changes kept. -->
    <data_reader profile_name="pgpc_status_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>128</max_samples>
          <max_instances>32</max_instances>
          <max_samples_per_instance>4</max_samples_per_instance>
          <allocated_samples>128</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <times>
        <heartbeatResponseDelay><sec>0</sec><nanosec>0</nanosec></heartbeatResponseDelay>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>
  </profiles>

  <!-- Same-process endpoints use the real transport too, so in-process tests see the
       path that separate processes use (see QOS.md: intraprocess KEEP_ALL stalls). -->
  <library_settings>
    <intraprocess_delivery>OFF</intraprocess_delivery>
  </library_settings>
</dds>
