# helmtune_test_support: what the process-level suites share (shell commands, child
# processes, tmux sessions, scratch directories, DDS domain ids, the @mcap/core install, two
# hosts in network namespaces), and its own tests.
find_package(nlohmann_json 3.11 REQUIRED)
set(helmtune_test_support_sources
    src/dds_domain.cpp
    src/mcap_core.cpp
    src/netns.cpp
    src/process.cpp
    src/pty_pair.cpp
    src/scratch_dir.cpp
    src/shell.cpp
    src/tmux.cpp)
add_library(helmtune_test_support STATIC ${helmtune_test_support_sources})
add_library(helmtune::test_support ALIAS helmtune_test_support)
target_include_directories(helmtune_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(helmtune_test_support PRIVATE GTest::gtest nlohmann_json::nlohmann_json
                      helmtune::warnings)

helmtune_add_tests(helmtune_test_support_tests SOURCES support_test.cpp
                   LIBS helmtune::test_support)
