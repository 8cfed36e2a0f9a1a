# helmtune-ctl: command-line client of helmtune-agent. The DDS-free parts (commands from the
# command line, formatting) are a library so that tests/onboard/ctl can test them without DDS.
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)

add_library(helmtune_ctl_core STATIC ctl.cpp cli.cpp)
add_library(helmtune::ctl_core ALIAS helmtune_ctl_core)
target_include_directories(helmtune_ctl_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(helmtune_ctl_core PUBLIC helmtune::transport helmtune::describe helmtune::network_options CLI11::CLI11
                      PRIVATE nlohmann_json::nlohmann_json helmtune::warnings)

add_executable(helmtune-ctl ctl_main.cpp)
target_link_libraries(helmtune-ctl PRIVATE helmtune::version helmtune::ctl_core helmtune::transport CLI11::CLI11
                      helmtune::warnings)
