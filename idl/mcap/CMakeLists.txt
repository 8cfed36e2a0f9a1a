# helmtune_mcap: MCAP log writer and reader (chunks compressed with zstd or lz4, or not), C++20,
# POSIX threads, libzstd and liblz4 (Debian libzstd-dev, liblz4-dev).
find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)  # the background fsync
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
set(helmtune_mcap_sources
    src/compression.cpp
    src/crc32.cpp
    src/parse.cpp
    src/reader.cpp
    src/records.cpp
    src/salvage.cpp
    src/writer.cpp)
add_library(helmtune_mcap STATIC ${helmtune_mcap_sources})
add_library(helmtune::mcap ALIAS helmtune_mcap)
target_include_directories(helmtune_mcap PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_definitions(helmtune_mcap PRIVATE HELMTUNE_MCAP_VERSION="${PROJECT_VERSION}")
target_link_libraries(helmtune_mcap PUBLIC Threads::Threads
                      PRIVATE PkgConfig::ZSTD PkgConfig::LZ4 helmtune::warnings)
target_compile_features(helmtune_mcap PUBLIC cxx_std_20)
set_target_properties(helmtune_mcap PROPERTIES POSITION_INDEPENDENT_CODE ON)
