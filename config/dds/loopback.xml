<?xml version="1.0" encoding="UTF-8"?>
<!--
  rwbc default DDS profile: everything stays on this host.
  - transports: shared memory, plus UDPv4 restricted to the loopback interface (UDP is needed to
    talk to Cyclone DDS peers, whose shared memory is iceoryx, not Fast DDS's);
  - the built-in transports are off, so nothing binds to another interface;
  - discovery is unicast only: an explicit metatraffic unicast locator (which also stops Fast DDS
    from adding its default discovery group) and 127.0.0.1 as the only initial peer;
  - user data locators are left to the transports: shared memory plus UDP on 127.0.0.1.
  Select it with FASTRTPS_DEFAULT_PROFILES_FILE (Fast DDS 2.9 ignores FASTDDS_DEFAULT_PROFILES_FILE)
  or let rwbc::dds::Participant load it (its default).
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>rwbc_shm</transport_id>
        <type>SHM</type>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>rwbc_udp_loopback</transport_id>
        <type>UDPv4</type>
        <!-- Unicast discovery probes participant ids 0..N-1 on 127.0.0.1. Fast DDS's default of 4
             is too few: ids are never reused within a process, and service, plant and a few
             clients on one domain easily exceed four. -->
        <maxInitialPeersRange>32</maxInitialPeersRange>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="rwbc_loopback" is_default_profile="true">
      <rtps>
        <name>rwbc</name>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>rwbc_shm</transport_id>
          <transport_id>rwbc_udp_loopback</transport_id>
        </userTransports>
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
</dds>
