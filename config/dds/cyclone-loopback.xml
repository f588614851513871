<?xml version="1.0" encoding="UTF-8"?>
<!--
  Cyclone DDS profile for rwbc clients on this host (the counterpart of loopback.xml): only the
  loopback interface, no multicast, unicast discovery of peers on 127.0.0.1 (Fast DDS peers
  included: loopback.xml is UDP on 127.0.0.1; loopback-shm.xml keeps that UDP transport next to
  its shared memory).
  Select it with CYCLONEDDS_URI=file://<path>/cyclone-loopback.xml; rwbc-cyclone-goal uses it
  when CYCLONEDDS_URI is unset.
-->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
      <ParticipantIndex>auto</ParticipantIndex>
      <!-- Fast DDS participants take unicast ports of indices 0.. too; probe enough of them. -->
      <MaxAutoParticipantIndex>31</MaxAutoParticipantIndex>
    </Discovery>
  </Domain>
</CycloneDDS>
