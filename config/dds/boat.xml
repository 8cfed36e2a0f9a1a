<?xml version="1.0" encoding="UTF-8" ?>
<!--
  helmtune field profile: the BOAT end of a boat/shore radio link (docs/network.md)
  =================================================================================

  The onboard agent uses it with `"dds": {"profiles_file": "dds/boat.xml"}` in its
  configuration, or helmtune-agent's option profiles (two hyphens) with
  config/dds/boat.xml. The shore end is
  shore.xml. Example addresses: the boat's radio is 192.168.50.1, the shore laptop's
  192.168.50.2; change them here, or give the options peer / interface (or the agent's dds.peers /
  dds.interfaces), which replace the file's.

  What it sets, and why (the same as the programs' options udp, peer ADDR, interface IF):
    * UDPv4 only, no shared memory: nothing bypasses the radio.
    * Interface allow-list: the radio's address only, not the boat's other links (a
      companion computer's ethernet, a cellular modem).
    * Unicast discovery: announcements go to the shore's discovery ports (an address without
      a port means the ports of the first four participants of the domain there), and the
      metatraffic unicast locator below (any allowed address, the participant's well-known
      port) replaces the default multicast locators: no multicast at all, which wifi carries
      badly.
    * Lease 30 s, announcements every 3 s (Fast DDS: 20 s and 3 s): a radio dropout of up to
      30 s is ridden out without losing the other side; a longer one is rediscovered within an
      announcement period of the link coming back (the reasons: kFieldLeaseDuration_s in
      idl/transport/include/helmtune/transport/node.hpp).

  The participant profile is helmtune_boat (give it with the option profile, or the agent's
  dds.profile): its own name, and its own transport id, so that one process may load both
  files (and config/fastdds_profiles.xml) beside each other. The domain id and participant
  name come from the program, the topic QoS from code.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>helmtune_boat_radio</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>192.168.50.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="helmtune_boat">
      <rtps>
        <builtin>
          <discovery_config>
            <leaseDuration>
              <sec>30</sec>
            </leaseDuration>
            <leaseAnnouncement>
              <sec>3</sec>
            </leaseAnnouncement>
          </discovery_config>
          <metatrafficUnicastLocatorList>
            <locator>
              <udpv4/>
            </locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator>
              <udpv4>
                <address>192.168.50.2</address>
              </udpv4>
            </locator>
          </initialPeersList>
        </builtin>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>helmtune_boat_radio</transport_id>
        </userTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
