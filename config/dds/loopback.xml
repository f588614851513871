<?xml version="1.0" encoding="UTF-8"?>
<!--
  rwbc default DDS profile: everything stays on this host, and nothing in shared memory.
  - transport: UDPv4 restricted to the loopback interface, nothing else (the built-in transports
    are off, so nothing binds to another interface, and Fast DDS's shared-memory transport is not
    used);
  - rwbc::dds::Participant sees that the profile has no shared-memory transport and turns
    data-sharing delivery off on every writer and reader it creates, so nothing is mapped from
    /dev/shm at all;
  - discovery is unicast only: an explicit metatraffic unicast locator (which also stops Fast DDS
    from adding its default discovery group) and 127.0.0.1 as the only initial peer.
  Why no shared memory: Fast DDS 2.9's shared-memory transport and data-sharing segments are
  guarded by interprocess mutexes that do not survive a peer killed while holding one. The live
  process then throws boost::interprocess "mutex timeout ... owner died" on a Fast DDS thread and
  terminates (seen with rwbc-service after a kill -9 of rwbc-plant). Over UDP a dead peer is just
  silent. The plant -> service -> plant loop costs the same on this host either way (README,
  bench_e2e). loopback-shm.xml is the shared-memory variant, for whom the latency matters more.
  Select a profile with FASTRTPS_DEFAULT_PROFILES_FILE (Fast DDS 2.9 ignores
  FASTDDS_DEFAULT_PROFILES_FILE) or let rwbc::dds::Participant load this one (its default).
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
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
          <transport_id>rwbc_udp_loopback</transport_id>
        </userTransports>
        <builtin>
          <!-- Announce every 0.5 s instead of Fast DDS's 3 s. A new participant (a client that
               starts) was often not matched until the next periodic announcement: `rwbc-cmd
               status` against a running service took 1.6-3.0 s in 7 of 20 runs, otherwise
               ~150 ms; with 0.5 s at most 0.6 s in 60 runs. More initial announcements
               (20 at 50 ms, tried in place of this) still stalled up to 3.0 s in 4 of 20 runs.
               Cost: each participant sends its announcement to its 32 initial-peer ports and
               its known peers six times as often, on loopback. The lease stays Fast DDS's 20 s. -->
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
