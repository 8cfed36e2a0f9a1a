# helmtune-certs: the fleet keystore for DDS Security. helmtune_certs is pure (the fleet
# description, the role table, the governance and permissions documents); helmtune_keystore
# runs openssl and writes the keystore; main.cpp only parses the command line.
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)

add_library(helmtune_certs STATIC src/fleet.cpp src/documents.cpp)
target_include_directories(helmtune_certs PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(helmtune_certs PRIVATE nlohmann_json::nlohmann_json helmtune_warnings)

add_library(helmtune_keystore STATIC src/openssl.cpp src/keystore.cpp)
target_link_libraries(helmtune_keystore PUBLIC helmtune_certs
                      PRIVATE nlohmann_json::nlohmann_json helmtune_warnings)

add_executable(helmtune-certs main.cpp)
target_link_libraries(helmtune-certs PRIVATE helmtune_version helmtune_keystore CLI11::CLI11 helmtune_warnings)
