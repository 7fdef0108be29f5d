<?xml version="1.0" encoding="UTF-8" ?>
<!--
  loopback.xml plus shared memory between local processes (pass it with
  --profile or COMAP_DDS_PROFILE). Faster per message, but not crash-safe
  with Fast DDS 2.9: a process killed with SIGKILL inside a shared-memory
  port can leave the others unable to receive (eProsima/Fast-DDS#5469), which
  is why it is not the default. Shared memory also needs a shared IPC
  namespace: containers that do not share one discover each other but
  exchange no data.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>comap_loopback_udp</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
        <!-- Initial peers are probed on this many participant ports: enough
             for every service, standby and CLI call of one run. -->
        <maxInitialPeersRange>32</maxInitialPeersRange>
        <!-- Socket buffers of 4 MB (the kernel caps them at net.core.rmem_max
             and wmem_max): with the default ones a 1.15 MB policy's 18
             fragments overflow a reader's receive buffer and are repaired
             by NACK (bench_policy_transfer, docs/training.md). -->
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>comap_shm</transport_id>
        <type>SHM</type>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="comap" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>comap_shm</transport_id>
          <transport_id>comap_loopback_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <!-- A participant that stops announcing itself (a crashed service)
               is dropped after 3 s instead of Fast DDS's default 20 s. -->
          <discovery_config>
            <leaseDuration><sec>3</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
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
