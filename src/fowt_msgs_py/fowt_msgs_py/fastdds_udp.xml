<?xml version="1.0" encoding="UTF-8"?>
<!-- fowt_msgs_py's transport profile for a graph split over hosts (fowt launch with transport udp,
     fowt_msgs_py.transport). Loaded by every node through FASTRTPS_DEFAULT_PROFILES_FILE.
     UDPv4 only: shared memory does not cross hosts, and a participant that offers it to a
     peer on its own host would take that path instead of the link under test.
     The times: Fast DDS's defaults repair a lost sample of a reliable writer only at the writer's
     next periodic heartbeat (3 s); a lockstep plant waits for that sample, so every loss stalls
     the run for up to 3 s. Here a writer with unacknowledged samples sends a heartbeat every
     10 ms, and the reader's ACKNACK and the writer's resend go out at once (5 ms each by default).
     The heartbeat runs only while a sample is unacknowledged: on a clean link that is the
     sample's round trip, a few heartbeats of ~60 bytes per writer and second. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>fowt_udpv4</transport_id>
        <type>UDPv4</type>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="fowt_udp_participant" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>fowt_udpv4</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
    <data_writer profile_name="fowt_udp_writer" is_default_profile="true">
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>10000000</nanosec>
        </heartbeatPeriod>
        <nackResponseDelay>
          <sec>0</sec>
          <nanosec>0</nanosec>
        </nackResponseDelay>
      </times>
    </data_writer>
    <data_reader profile_name="fowt_udp_reader" is_default_profile="true">
      <times>
        <heartbeatResponseDelay>
          <sec>0</sec>
          <nanosec>0</nanosec>
        </heartbeatResponseDelay>
      </times>
    </data_reader>
  </profiles>
</dds>
