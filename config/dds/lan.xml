<?xml version="1.0" encoding="UTF-8"?>
<!--
  rwbc profile for a real robot network: standard multicast discovery on every interface.
  NEVER use it on the shared development and CI machines (see ENVIRONMENT.md, the network rule):
  tests, demos and benchmarks there use loopback.xml.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="rwbc_lan" is_default_profile="true">
      <rtps>
        <name>rwbc</name>
        <useBuiltinTransports>true</useBuiltinTransports>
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
