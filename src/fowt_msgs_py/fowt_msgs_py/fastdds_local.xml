<?xml version="1.0" encoding="UTF-8"?>
<!-- fowt_msgs_py's transport profile for a graph on one host (fowt launch's default transport,
     fowt_msgs_py.transport): Fast DDS's own transports (shared memory, UDP), and the reliable
     protocol's times of fastdds_udp.xml with a 50 ms heartbeat.
     Why: a reader acknowledges samples only when the writer heartbeats, and Fast DDS's
     periodic heartbeat is 3 s. Every node drains its writers before it exits (every matched
     reader acknowledged every sample: nothing lost), so each run ended with up to a
     heartbeat's wait: 1.2 s of a 120 s lockstep run that stepped for 4 s, and the KEEP_ALL
     histories of a lockstep run held samples that long. With 50 ms the drain takes at most
     that. On one host nothing is lost on the way, so the UDP profile's 10 ms (loss repair)
     is not needed; a writer heartbeats only while a sample is unacknowledged. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <data_writer profile_name="fowt_local_writer" is_default_profile="true">
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>50000000</nanosec>
        </heartbeatPeriod>
        <nackResponseDelay>
          <sec>0</sec>
          <nanosec>0</nanosec>
        </nackResponseDelay>
      </times>
    </data_writer>
    <data_reader profile_name="fowt_local_reader" is_default_profile="true">
      <times>
        <heartbeatResponseDelay>
          <sec>0</sec>
          <nanosec>0</nanosec>
        </heartbeatResponseDelay>
      </times>
    </data_reader>
  </profiles>
</dds>
