# The Debian packages as `./dev package` makes them (CPack from this build tree): unpacked into
# a scratch folder, the programs run from there; Depends names installed Debian packages; the
# two packages share no file.
helmtune_add_tests(helmtune_package_tests SOURCES package_test.cpp LIBS helmtune::test_support)
target_compile_definitions(helmtune_package_tests PRIVATE
                           HELMTUNE_BINARY_DIR="${PROJECT_BINARY_DIR}"
                           HELMTUNE_VERSION="${PROJECT_VERSION}")
add_dependencies(helmtune_package_tests helmtune-agent helmtune-ground helmtune-ctl helmtune-log
                 helmtune-certs helmtune-vessel)
