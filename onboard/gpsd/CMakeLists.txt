# helmtune_gpsd: heading, speed and course from a gpsd daemon through libgps (Debian's
# libgps-dev). Only this library sees gps.h; its header hides libgps behind a pimpl.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBGPS REQUIRED IMPORTED_TARGET libgps)

set(helmtune_gpsd_sources
    src/gpsd_client.cpp)
add_library(helmtune_gpsd STATIC ${helmtune_gpsd_sources})
add_library(helmtune::gpsd ALIAS helmtune_gpsd)
target_include_directories(helmtune_gpsd PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(helmtune_gpsd PRIVATE PkgConfig::LIBGPS helmtune::warnings)
