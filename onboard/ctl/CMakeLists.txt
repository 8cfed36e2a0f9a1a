# helmtune-ctl: command-line client of helmtune-agent. The DDS-free parts (commands from the
# command line, formatting) are a library so that tests/ctl can test them without DDS.
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)

add_library(helmtune_ctl_core STATIC ctl.cpp cli.cpp)
target_include_directories(helmtune_ctl_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(helmtune_ctl_core PUBLIC helmtune_transport helmtune_network_options CLI11::CLI11
                      PRIVATE nlohmann_json::nlohmann_json helmtune_warnings)

add_executable(helmtune-ctl ctl_main.cpp)
target_link_libraries(helmtune-ctl PRIVATE helmtune_version helmtune_ctl_core helmtune_transport CLI11::CLI11
                      helmtune_warnings)
