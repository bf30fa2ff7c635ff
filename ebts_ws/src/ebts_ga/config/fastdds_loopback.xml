<?xml version="1.0" encoding="UTF-8"?>
<!--
  EBTS default Fast DDS profile: every socket on loopback (127.0.0.1) plus shared
  memory, so a one-machine run never sends or listens on another interface.
  To spread workers over several hosts, source the workspace with
  EBTS_DDS_LOOPBACK=0 (see README, "Several hosts").
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>ebts_udp_loopback</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList>
        <address>127.0.0.1</address>
      </interfaceWhiteList>
      <!-- Peers are found by unicast to 127.0.0.1 ports of participant ids
           0..N-1; the default N (4) is too few for a coordinator, its workers
           and the tools on one machine. -->
      <maxInitialPeersRange>32</maxInitialPeersRange>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>ebts_shm</transport_id>
      <type>SHM</type>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="ebts_loopback" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>ebts_udp_loopback</transport_id>
        <transport_id>ebts_shm</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
      <builtin>
        <!-- A participant that starts after another's first announcements
             learns of it from the next periodic one: every 3 s by default, so
             a coordinator's local workers waited 3 s for the run in most runs
             (docs/performance-log.md, "2026-12-24 (eighth session)"). -->
        <discovery_config>
          <leaseAnnouncement>
            <sec>0</sec>
            <nanosec>500000000</nanosec>
          </leaseAnnouncement>
        </discovery_config>
        <metatrafficUnicastLocatorList>
          <locator>
            <udpv4>
              <address>127.0.0.1</address>
            </udpv4>
          </locator>
        </metatrafficUnicastLocatorList>
        <initialPeersList>
          <locator>
            <udpv4>
              <address>127.0.0.1</address>
            </udpv4>
          </locator>
        </initialPeersList>
      </builtin>
    </rtps>
  </participant>
</profiles>
