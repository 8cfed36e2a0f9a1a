# helmtune_transport: Node / Writer<T> / Reader<T> over Fast DDS with the helmtune QoS presets.
file(GLOB helmtune_transport_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(helmtune_transport STATIC ${helmtune_transport_sources})
target_include_directories(helmtune_transport PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(helmtune_transport PUBLIC helmtune_msgs PRIVATE helmtune_warnings)
target_compile_features(helmtune_transport PUBLIC cxx_std_20)
