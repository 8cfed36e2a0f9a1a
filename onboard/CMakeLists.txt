add_subdirectory(io)
add_subdirectory(field)
add_subdirectory(agent)
find_package(CLI11 REQUIRED)

find_package(PkgConfig REQUIRED)
pkg_check_modules(libsystemd REQUIRED IMPORTED_TARGET libsystemd)
add_executable(helmtune-agent agent_main.cpp dds_adapter.cpp service_notify.cpp)
target_link_libraries(helmtune-agent PRIVATE helmtune::version helmtune::agent_core helmtune::describe helmtune::transport helmtune::network_options
                      helmtune::recording CLI11::CLI11 PkgConfig::libsystemd
                      helmtune::warnings)

find_package(nlohmann_json 3.11 REQUIRED)
add_executable(helmtune-sim sim_main.cpp)
target_link_libraries(helmtune-sim PRIVATE helmtune::common nlohmann_json::nlohmann_json
                      helmtune::warnings)
add_subdirectory(ctl)
add_subdirectory(gpsd)
add_subdirectory(vessel)
