# helmtune_transport: Node / Writer<T> / Reader<T> over Fast DDS with the helmtune QoS presets.
set(helmtune_transport_sources
    src/cdr.cpp
    src/endpoint_core.cpp
    src/node.cpp
    src/security.cpp)
add_library(helmtune_transport STATIC ${helmtune_transport_sources})
add_library(helmtune::transport ALIAS helmtune_transport)
target_include_directories(helmtune_transport PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
find_package(nlohmann_json 3.11 REQUIRED)
target_link_libraries(helmtune_transport PUBLIC helmtune::msgs
                      PRIVATE nlohmann_json::nlohmann_json helmtune::warnings)
target_compile_features(helmtune_transport PUBLIC cxx_std_20)

# The peer and interface address rules alone (address.hpp), for code that checks addresses
# without speaking DDS (the agent's configuration).
add_library(helmtune_transport_address INTERFACE)
add_library(helmtune::transport_address ALIAS helmtune_transport_address)
target_include_directories(helmtune_transport_address INTERFACE
                           ${CMAKE_CURRENT_SOURCE_DIR}/include)

# The programs' network options (network_options.hpp, header-only, CLI11).
find_package(CLI11 REQUIRED)
add_library(helmtune_network_options INTERFACE)
add_library(helmtune::network_options ALIAS helmtune_network_options)
target_link_libraries(helmtune_network_options INTERFACE helmtune::transport CLI11::CLI11)
