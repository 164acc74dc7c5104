<?xml version="1.0" encoding="UTF-8"?>
<!-- roleswap's default Cyclone DDS 0.10 configuration: loopback only, no multicast, unicast discovery.
     Every test, example and benchmark runs with it. The library builds the same XML itself
     (roleswap::transport::loopback_config()) and hands it to dds_create_domain; this file is the
     CYCLONEDDS_URI safety net for tools such as ddsperf:
       CYCLONEDDS_URI=file://$PWD/config/cyclonedds-loopback.xml ddsperf ...
     For a real robot network see docs/transport.md ("Running on a robot network"). -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces>
        <NetworkInterface address="127.0.0.1"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>50</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
