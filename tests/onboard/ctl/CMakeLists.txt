# helmtune-ctl: command lines -> Command, formatting, and the program against a fake agent.
find_package(nlohmann_json REQUIRED)

helmtune_add_tests(helmtune_ctl_tests SOURCES ctl_test.cpp
                   LIBS helmtune::ctl_core helmtune::transport helmtune::test_support
                        nlohmann_json::nlohmann_json)
add_dependencies(helmtune_ctl_tests helmtune-ctl)
target_compile_definitions(helmtune_ctl_tests PRIVATE HELMTUNE_CTL="$<TARGET_FILE:helmtune-ctl>")
