# helmtune_transport: Node / Writer<T> / Reader<T> over Fast DDS with the helmtune QoS presets.
file(GLOB helmtune_transport_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(helmtune_transport STATIC ${helmtune_transport_sources})
target_include_directories(helmtune_transport PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
find_package(nlohmann_json 3.11 REQUIRED)
target_link_libraries(helmtune_transport PUBLIC helmtune_msgs
                      PRIVATE nlohmann_json::nlohmann_json helmtune_warnings)
target_compile_features(helmtune_transport PUBLIC cxx_std_20)

# The peer and interface address rules alone (address.hpp), for code that checks addresses
# without speaking DDS (the agent's configuration).
add_library(helmtune_transport_address INTERFACE)
target_include_directories(helmtune_transport_address INTERFACE
                           ${CMAKE_CURRENT_SOURCE_DIR}/include)

# The programs' network options (network_options.hpp, header-only, CLI11).
find_package(CLI11 REQUIRED)
add_library(helmtune_network_options INTERFACE)
target_link_libraries(helmtune_network_options INTERFACE helmtune_transport CLI11::CLI11)
