# helmtune_io: the vessel's device links (serial ports, UDP datagrams) and the Pololu Maestro
# servo controller protocol, on POSIX and the standard library only.
set(helmtune_io_sources
    src/byte_stream.cpp
    src/maestro.cpp
    src/serial_port.cpp
    src/udp_receiver.cpp)
add_library(helmtune_io STATIC ${helmtune_io_sources})
add_library(helmtune::io ALIAS helmtune_io)
target_include_directories(helmtune_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(helmtune_io PRIVATE helmtune::warnings)
