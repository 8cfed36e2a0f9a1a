# helmtune_agent_core: the onboard agent without its main() (configuration, gains store,
# supervisor), so that the tests link it.
find_package(nlohmann_json 3.11 REQUIRED)

set(helmtune_agent_core_sources
    src/command.cpp
    src/command_gate.cpp
    src/config.cpp
    src/field_devices.cpp
    src/gains_store.cpp
    src/limits.cpp
    src/supervisor.cpp
    src/tuning_worker.cpp
    src/vehicle_io.cpp)
add_library(helmtune_agent_core STATIC ${helmtune_agent_core_sources})
add_library(helmtune::agent_core ALIAS helmtune_agent_core)
target_include_directories(helmtune_agent_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
find_package(Threads REQUIRED)
target_link_libraries(helmtune_agent_core PUBLIC helmtune::common nlohmann_json::nlohmann_json
                      Threads::Threads PRIVATE helmtune::transport_address helmtune::io helmtune::field helmtune::gpsd helmtune::warnings)
