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
