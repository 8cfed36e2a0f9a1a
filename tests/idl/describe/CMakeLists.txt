helmtune_add_tests(helmtune_describe_tests SOURCES describe_test.cpp LIBS helmtune::describe)
target_compile_definitions(helmtune_describe_tests
                           PRIVATE HELMTUNE_IDL_PATH="${PROJECT_SOURCE_DIR}/idl/helmtune.idl")
