# helmtune_agent_core: the onboard agent without its main() (configuration, gains store,
# supervisor), so that the tests link it.
find_package(nlohmann_json 3.11 REQUIRED)

file(GLOB helmtune_agent_core_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(helmtune_agent_core STATIC ${helmtune_agent_core_sources})
target_include_directories(helmtune_agent_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
find_package(Threads REQUIRED)
target_link_libraries(helmtune_agent_core PUBLIC helmtune_common nlohmann_json::nlohmann_json
                      Threads::Threads PRIVATE helmtune_transport_address helmtune_io helmtune_field helmtune_gpsd helmtune_warnings)
