# helmtune-certs: the fleet keystore for DDS Security. helmtune_certs is pure (the fleet
# description, the role table, the governance and permissions documents); helmtune_keystore
# runs openssl and writes the keystore; main.cpp only parses the command line.
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)

add_library(helmtune_certs STATIC src/fleet.cpp src/documents.cpp)
add_library(helmtune::certs ALIAS helmtune_certs)
target_include_directories(helmtune_certs PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(helmtune_certs PRIVATE nlohmann_json::nlohmann_json helmtune::warnings)

add_library(helmtune_keystore STATIC src/openssl.cpp src/keystore.cpp)
add_library(helmtune::keystore ALIAS helmtune_keystore)
target_link_libraries(helmtune_keystore PUBLIC helmtune::certs
                      PRIVATE nlohmann_json::nlohmann_json helmtune::warnings)

add_executable(helmtune-certs main.cpp)
target_link_libraries(helmtune-certs PRIVATE helmtune::version helmtune::keystore CLI11::CLI11 helmtune::warnings)
