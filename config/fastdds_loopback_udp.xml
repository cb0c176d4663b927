<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS profile: this host only, over loopback UDP, without the shared-memory transport.

  Why: with Fast DDS 2.14 (Jazzy), a process that sends over shared memory and
  opens the port of a participant that has just joined runs the port's health
  check, which can sleep a third of healthy_check_timeout_ms (333 ms by default)
  while the transport's locks are held: every message that process sends is
  held back meanwhile. bench/join_stall.py shows it; the README's Middleware
  section has the trace and the figures.

  Use it for the planner and the nodes around it, all with the same settings:
    export ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT
    export FASTRTPS_DEFAULT_PROFILES_FILE=<share>/sepso_planner/config/fastdds_loopback_udp.xml
  SYSTEM_DEFAULT matters: under LOCALHOST, rmw_fastrtps_cpp replaces the
  profile's transports with its own shared-memory and UDP pair.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>loopback_udp</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList>
        <address>127.0.0.1</address>
      </interfaceWhiteList>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="loopback_udp_participant" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>loopback_udp</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
</profiles>
