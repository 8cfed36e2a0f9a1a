# helmtune-certs: the fleet description and its errors, the governance and permissions of
# each role, and the keystore made by the program with the real openssl.
helmtune_add_tests(helmtune_certs_tests SOURCES fleet_test.cpp documents_test.cpp keystore_test.cpp
                   LIBS helmtune::keystore helmtune::test_support)
add_dependencies(helmtune_certs_tests helmtune-certs)
target_compile_definitions(helmtune_certs_tests PRIVATE
                           HELMTUNE_CERTS="$<TARGET_FILE:helmtune-certs>"
                           HELMTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
