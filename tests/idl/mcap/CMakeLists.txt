# helmtune_mcap tests; McapTs.* runs tests/idl/mcap/ts/read_mcap.mjs with Node.js (installs
# @mcap/core into tests/idl/mcap/ts/node_modules with npm ci on first use).
find_package(nlohmann_json 3.11 REQUIRED)
helmtune_add_tests(helmtune_mcap_tests SOURCES mcap_test.cpp
                   LIBS helmtune::mcap helmtune::test_support nlohmann_json::nlohmann_json)
target_compile_definitions(helmtune_mcap_tests
                           PRIVATE HELMTUNE_MCAP_TS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/ts")
