# helmtune_add_tests(NAME SOURCES... LIBS...): one GoogleTest executable, tests discovered by ctest.
function(helmtune_add_tests name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main helmtune::warnings)
  if(HELMTUNE_SANITIZE)
    # GCC 12 with the sanitizers reports maybe-uninitialized inside std::regex's std::function
    # members (a false positive of the instrumented optimiser, not our code).
    target_compile_options(${name} PRIVATE -Wno-maybe-uninitialized)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
                       PROPERTIES TIMEOUT 600 FIXTURES_REQUIRED helmtune_dds_shm)
endfunction()

# Shared-memory segments left by crashed DDS participants are removed once, before any test
# runs: cleaning while other tests' participants start races with them.
add_test(NAME DdsSharedMemoryClean
         COMMAND sh -c "command -v fastdds >/dev/null 2>&1 && fastdds shm clean >/dev/null 2>&1 || true")
set_tests_properties(DdsSharedMemoryClean PROPERTIES FIXTURES_SETUP helmtune_dds_shm)

add_subdirectory(support)
add_subdirectory(common)
add_subdirectory(dds)
add_subdirectory(onboard)
add_subdirectory(field)
add_subdirectory(agent)
# tests/agent reaches the library through tests/mcap/mcap_ts.hpp until it includes it itself.
target_link_libraries(helmtune_agent_process_tests PRIVATE helmtune::test_support)
add_subdirectory(ctl)
add_subdirectory(ground)
add_subdirectory(ground_e2e)
add_subdirectory(mcap)
add_subdirectory(recording)
add_subdirectory(ground_replay)
add_subdirectory(log)
add_subdirectory(io)
add_subdirectory(gpsd)
add_subdirectory(field_vehicle)
add_subdirectory(vessel)
add_subdirectory(netns)
add_subdirectory(certs)
add_subdirectory(fuzz)
add_subdirectory(package)
