<?xml version="1.0" encoding="UTF-8"?>
<!--
  rwbc profile for a real robot network: standard multicast discovery on every interface.
  NEVER use it on the shared development and CI machines, where no DDS traffic may leave the
  loopback interface: tests, demos and benchmarks there use loopback.xml.
  UDPv4 only, like loopback.xml and for the same reason: Fast DDS 2.9's shared-memory transport
  and data sharing can make a live process terminate after a peer on the same host was killed
  (see loopback.xml). rwbc::dds turns data sharing off when the profile has no shared memory.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>rwbc_lan_udp</transport_id>
        <type>UDPv4</type>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="rwbc_lan" is_default_profile="true">
      <rtps>
        <name>rwbc</name>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>rwbc_lan_udp</transport_id>
        </userTransports>
        <builtin>
          <metatrafficMulticastLocatorList>
            <locator>
              <udpv4>
                <address>239.255.0.1</address>
              </udpv4>
            </locator>
          </metatrafficMulticastLocatorList>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
