# helmtune_field: decoding of the vessel's own sensors (NMEA 0183 heading, GNSS and propeller
# sentences). Standard library only: no DDS, no terminal, no clock.
set(helmtune_field_sources
    src/nmea.cpp
    src/nmea_format.cpp)
add_library(helmtune_field STATIC ${helmtune_field_sources})
add_library(helmtune::field ALIAS helmtune_field)
target_include_directories(helmtune_field PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(helmtune_field PRIVATE helmtune::warnings)
