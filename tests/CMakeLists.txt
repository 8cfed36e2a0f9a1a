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
  # HELMTUNE_TEST_LABELS: the labels of the folder (tests/e2e sets e2e).
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
                       PROPERTIES TIMEOUT 600 FIXTURES_REQUIRED helmtune_dds_shm
                                  LABELS "${HELMTUNE_TEST_LABELS}")
endfunction()

# Shared-memory segments left by crashed DDS participants are removed once, before any test
# runs: cleaning while other tests' participants start races with them.
add_test(NAME DdsSharedMemoryClean
         COMMAND sh -c "command -v fastdds >/dev/null 2>&1 && fastdds shm clean >/dev/null 2>&1 || true")
set_tests_properties(DdsSharedMemoryClean PROPERTIES FIXTURES_SETUP helmtune_dds_shm)

# The folders mirror the source tree: common/, idl/, onboard/, ground/; e2e/ holds the tests
# of whole programs talking to each other (ctest label e2e), fuzz/ the parsers' corpora.
add_subdirectory(support)
add_subdirectory(common)
add_subdirectory(idl/describe)
add_subdirectory(idl/transport)
add_subdirectory(idl/mcap)
add_subdirectory(idl/recording)
add_subdirectory(onboard/agent)
add_subdirectory(onboard/field)
add_subdirectory(onboard/ctl)
add_subdirectory(onboard/io)
add_subdirectory(onboard/gpsd)
add_subdirectory(onboard/vessel)
add_subdirectory(ground/core)
add_subdirectory(ground/app)
add_subdirectory(ground/log)
add_subdirectory(ground/certs)
add_subdirectory(e2e)
add_subdirectory(fuzz)
