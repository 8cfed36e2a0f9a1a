# helmtune_transport tests: in-process round trips, latching, keyed instances, and round trips
# through a second process (helmtune_transport_echo_peer).
add_executable(helmtune_transport_echo_peer echo_peer.cpp)
target_link_libraries(helmtune_transport_echo_peer PRIVATE helmtune::transport helmtune::warnings)

helmtune_add_tests(helmtune_transport_tests SOURCES transport_test.cpp cdr_test.cpp fair_queue_test.cpp
                   network_test.cpp
                   LIBS helmtune::transport helmtune::network_options helmtune::test_support)
add_dependencies(helmtune_transport_tests helmtune_transport_echo_peer)
target_compile_definitions(helmtune_transport_tests PRIVATE
  HELMTUNE_FASTDDS_PROFILES="${PROJECT_SOURCE_DIR}/config/fastdds_profiles.xml"
  HELMTUNE_BOAT_PROFILES="${PROJECT_SOURCE_DIR}/config/dds/boat.xml"
  HELMTUNE_SHORE_PROFILES="${PROJECT_SOURCE_DIR}/config/dds/shore.xml"
  HELMTUNE_ECHO_PEER="$<TARGET_FILE:helmtune_transport_echo_peer>")
