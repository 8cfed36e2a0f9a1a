# helmtune-vessel: the simulated vessel as its own process, speaking NMEA 0183 and the Maestro
# servo protocol on pseudo-terminals (hardware in the loop). helmtune_vessel_core holds what
# the tests link: the vessel behind its devices (no clock) and the pty device.
find_package(CLI11 REQUIRED)

add_library(helmtune_vessel_core STATIC src/hil_vessel.cpp src/pty_device.cpp)
add_library(helmtune::vessel_core ALIAS helmtune_vessel_core)
target_include_directories(helmtune_vessel_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(helmtune_vessel_core PUBLIC helmtune::common helmtune::io
                      PRIVATE helmtune::field helmtune::warnings)

add_executable(helmtune-vessel vessel_main.cpp)
target_link_libraries(helmtune-vessel PRIVATE helmtune::version helmtune::vessel_core helmtune::agent_core
                      CLI11::CLI11 helmtune::warnings)
