<?xml version="1.0" encoding="UTF-8" ?>
<!--
  helmtune Fast DDS profiles
  ==========================

  Participant profiles for the helmtune programs (onboard agent, command-line client, ground
  station). A program uses this file when it is given one, e.g. NodeOptions::profiles_file in
  helmtune::transport (idl/transport/include/helmtune/transport/node.hpp); without a file the
  Node configures itself from code (Transport::Local: this machine only).

  Profiles
    helmtune_participant        Deployment: shared memory between programs on one computer,
                                UDPv4 on every interface towards the other computers (agent on
                                the boat, ground station ashore), multicast discovery.
    helmtune_participant_local  This machine only: shared memory plus UDPv4 restricted to
                                127.0.0.1; discovery travels over shared memory (and loopback),
                                nothing is sent on any other interface. The same as
                                Transport::Local.

  What the file does not set
    * The domain id: the program passes it (its own option, else HELMTUNE_DOMAIN_ID, else 0),
      so one file serves every domain.
    * The participant name: the program sets it ("agent", "client", ...).
    * Topic QoS: it is fixed per topic in code (the table is in idl/helmtune.idl), because a
      writer and reader of one topic must agree on it.

  To restrict the deployment profile to one network (e.g. the telemetry radio link), add an
  <interfaceWhiteList> with that interface's address to the helmtune_udpv4 descriptor.
  After a crash, stale shared-memory segments can be removed with `fastdds shm clean`.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>helmtune_shm</transport_id>
        <type>SHM</type>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>helmtune_udpv4</transport_id>
        <type>UDPv4</type>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>helmtune_udpv4_loopback</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="helmtune_participant">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>helmtune_shm</transport_id>
          <transport_id>helmtune_udpv4</transport_id>
        </userTransports>
      </rtps>
    </participant>

    <participant profile_name="helmtune_participant_local">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>helmtune_shm</transport_id>
          <transport_id>helmtune_udpv4_loopback</transport_id>
        </userTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
