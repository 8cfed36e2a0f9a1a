# helmtune-vessel: the simulated vessel as its own process, speaking NMEA 0183 and the Maestro
# servo protocol on pseudo-terminals (hardware in the loop). helmtune_vessel_core holds what
# the tests link: the vessel behind its devices (no clock) and the pty device.
find_package(CLI11 REQUIRED)

add_library(helmtune_vessel_core STATIC src/hil_vessel.cpp src/pty_device.cpp)
target_include_directories(helmtune_vessel_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(helmtune_vessel_core PUBLIC helmtune_common helmtune_io
                      PRIVATE helmtune_field helmtune_warnings)

add_executable(helmtune-vessel vessel_main.cpp)
target_link_libraries(helmtune-vessel PRIVATE helmtune_version helmtune_vessel_core helmtune_agent_core
                      CLI11::CLI11 helmtune_warnings)
