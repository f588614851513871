<?xml version="1.0" encoding="UTF-8"?>
<!--
  rwbc loopback profile WITH shared memory: loopback.xml plus Fast DDS's shared-memory transport,
  and (because the profile names a shared-memory transport) data-sharing delivery on the
  endpoints rwbc::dds creates.
  - transports: shared memory, plus UDPv4 restricted to the loopback interface (UDP is needed to
    talk to Cyclone DDS peers, whose shared memory is iceoryx, not Fast DDS's);
  - discovery and locators as in loopback.xml: unicast on 127.0.0.1, no multicast.
  WARNING: with Fast DDS 2.9 a process killed with -9 while it holds one of the shared-memory
  mutexes can make a live peer terminate (boost::interprocess "mutex timeout ... owner died"), and
  killed processes leave files in /dev/shm: run `rwbc-shm-clean` after a crash. That is why
  loopback.xml, the default, does without it.
  Select it with FASTRTPS_DEFAULT_PROFILES_FILE=config/dds/loopback-shm.xml.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>rwbc_shm_profile_shm</transport_id>
        <type>SHM</type>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>rwbc_shm_profile_udp</transport_id>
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

    <participant profile_name="rwbc_loopback_shm" is_default_profile="true">
      <rtps>
        <name>rwbc</name>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>rwbc_shm_profile_shm</transport_id>
          <transport_id>rwbc_shm_profile_udp</transport_id>
        </userTransports>
        <builtin>
          <!-- Announce every 0.5 s instead of Fast DDS's 3 s, as loopback.xml does (why and what
               it costs: see there). -->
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
</dds>
