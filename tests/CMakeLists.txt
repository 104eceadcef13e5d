find_package(GTest REQUIRED)
include(GoogleTest)

# Counts heap allocations (malloc interposition) so a test can prove a step() allocates nothing.
# Not usable under the sanitizers, which own malloc themselves.
add_library(pgpc_test_support STATIC support/malloc_counter.cpp)
target_include_directories(pgpc_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
pgpc_warnings(pgpc_test_support)

add_subdirectory(unit)
if(PGPC_BUILD_DDS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/integration/CMakeLists.txt)
  add_subdirectory(integration)
endif()
if(PGPC_BUILD_BENCHMARKS)
  add_subdirectory(benchmark)
endif()
