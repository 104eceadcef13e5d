find_package(GTest REQUIRED)
include(GoogleTest)

# Counts heap allocations (malloc interposition) so a test can prove a step() allocates nothing.
# Not usable under the sanitizers, which own malloc themselves.
add_library(pgpc_test_support STATIC support/malloc_counter.cpp)
target_include_directories(pgpc_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
# For dds/fastdds_call.hpp only (header only, no Fast DDS): allocations inside Fast DDS calls.
target_include_directories(pgpc_test_support PRIVATE ${PROJECT_SOURCE_DIR}/components)
pgpc_warnings(pgpc_test_support)

add_subdirectory(unit)
if(PGPC_BUILD_DDS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/integration/CMakeLists.txt)
  add_subdirectory(integration)
endif()
if(PGPC_BUILD_BENCHMARKS)
  add_subdirectory(benchmark)
endif()

# The paper's figures end to end over DDS (deploy/report.py): every run completes and the
# relations the paper shows hold (antibacklash: no sign change; smoothing: smaller increments and
# a larger error; with drives and gears: a larger error than ideal). Exit code 1 otherwise.
# Serial: one of its runs is realtime. Domains 190-194.
if(PGPC_BUILD_DDS)
  find_program(PGPC_SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
  add_test(NAME Report.ReproducesThePapersRelationsOverDds
           COMMAND ${PGPC_SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/deploy/report.py
                   --bin ${CMAKE_BINARY_DIR}/bin --out ${CMAKE_BINARY_DIR}/test-report
                   --domain 190 --no-plots)
  set_tests_properties(Report.ReproducesThePapersRelationsOverDds PROPERTIES
                       LABELS integration RUN_SERIAL TRUE TIMEOUT 300 FIXTURES_SETUP report_runs)
  # The plotter on one of those runs: every figure written, re-read, axes with units.
  add_test(NAME Report.PlotsOfARunAreWrittenAndReadable
           COMMAND ${PGPC_SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/deploy/plot.py
                   ${CMAKE_BINARY_DIR}/test-report/fig3b --check)
  set_tests_properties(Report.PlotsOfARunAreWrittenAndReadable PROPERTIES
                       LABELS integration TIMEOUT 120 FIXTURES_REQUIRED report_runs)
  # deploy/run install-units: the units of the sim and hardware deployments pass
  # `systemd-analyze verify` and match the deploy file.
  add_test(NAME Units.VerifiedAndMatchingTheDeployFile
           COMMAND ${PGPC_SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/tests/deploy/units_test.py
                   ${CMAKE_BINARY_DIR}/bin)
  set_tests_properties(Units.VerifiedAndMatchingTheDeployFile PROPERTIES LABELS integration TIMEOUT 60)
endif()
