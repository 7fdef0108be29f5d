<?xml version="1.0" encoding="UTF-8" ?>
<!--
  comap across hosts on one network (pass it with --profile or
  COMAP_DDS_PROFILE on every host): UDPv4 on every interface, discovery by
  multicast (Fast DDS's default, 239.255.0.1), no shared memory, so that
  processes in separate network namespaces or containers, which may still
  share /dev/shm, never try to meet there. Every service, worker and CLI call
  of the fleet uses the same profile and the same domain.

  The same 3 s lease as loopback.xml: a crashed participant is dropped after
  3 s. Where the network has no multicast, copy this file and list the
  other hosts under builtin/initialPeersList (see loopback.xml for the form).

  tests/integration/training_service_test.cpp runs a learner and its
  workers on two network namespaces joined by a veth pair with it.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>comap_lan_udp</transport_id>
        <type>UDPv4</type>
        <!-- As loopback.xml's: 4 MB socket buffers, capped by the kernel at
             net.core.rmem_max and wmem_max (raise those on the hosts). -->
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="comap" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>comap_lan_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>3</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
