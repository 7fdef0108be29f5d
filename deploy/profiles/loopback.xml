<?xml version="1.0" encoding="UTF-8" ?>
<!--
  comap's default Fast DDS profile: every byte stays on this machine. UDPv4
  bound to 127.0.0.1 only; discovery by unicast to 127.0.0.1 (no multicast at
  all), so nothing is ever sent to another address. Every test and every
  local run uses it, and so can containers on the host network.

  No shared memory, on purpose: with Fast DDS 2.9's shared-memory transport a
  process killed with SIGKILL while it is inside a port can leave the others
  unable to receive from anyone, the restarted process included
  (eProsima/Fast-DDS#5469, open); comap's services are built to survive a
  crash, and over UDP a restarted process simply binds its ports again.
  shm.xml adds shared memory for runs that want the last fraction of a
  millisecond per step and can afford that risk.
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
    </transport_descriptors>

    <participant profile_name="comap" is_default_profile="true">
      <rtps>
        <userTransports>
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
