find_package(Threads REQUIRED)

# Integration tests over real loopback DDS. Domain ids: the dds_* tests use 100-109 (one
# per test case, so they may run in parallel), but dds_secure_rtps_test 154-156 and
# dds_validating_transport_test 157-159 (the RTPS attack tests' range, 150-159); other
# integration tests use other ranges.
file(GLOB PGPC_DDS_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/dds_*_test.cpp)
add_executable(pgpc_dds_tests ${PGPC_DDS_TESTS})
target_link_libraries(pgpc_dds_tests PRIVATE pgpc_dds pgpc_run pgpc_test_support GTest::gtest
                      GTest::gmock GTest::gtest_main)
# The recorder's table and the controller's reference ring, tested on their own.
target_sources(pgpc_dds_tests PRIVATE ${PROJECT_SOURCE_DIR}/components/recorder/sample_table.cpp)
target_include_directories(pgpc_dds_tests PRIVATE ${PROJECT_SOURCE_DIR}/components/recorder
                           ${PROJECT_SOURCE_DIR}/components/gpc_controller)
target_compile_definitions(pgpc_dds_tests PRIVATE
  PGPC_QOS_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/profiles.xml"
  PGPC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
pgpc_warnings(pgpc_dds_tests)
set(pgpc_dds_test_environment)
if(PGPC_SANITIZE)
  # libfastrtps 2.9.1 (Debian) itself deletes with a mismatched size in RTPSWriter's destructor
  # (~RTPSWriter, reached from DataWriter deletion); not our code, so that one check is off.
  set(pgpc_dds_test_environment ENVIRONMENT ASAN_OPTIONS=new_delete_type_mismatch=0)
endif()
gtest_discover_tests(pgpc_dds_tests
  PROPERTIES LABELS integration TIMEOUT 60 ${pgpc_dds_test_environment}
  DISCOVERY_TIMEOUT 60)

# Process-level tests: the real executables (and deploy/launch) as separate processes over
# loopback DDS, compared with gpc_offline. Domain ids 110-149, one per test case; every test
# has its own temp dir; nothing a test starts outlives it (support/child_process.hpp).
add_library(pgpc_process_test_support STATIC
  support/child_process.cpp support/run_files.cpp support/log_compare.cpp support/system_run.cpp
  support/rtps_attack.cpp support/lockstep_check.cpp)
# tests/support for rtps_builder.hpp (header only; not the malloc counter's library).
target_include_directories(pgpc_process_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support
                           ${PROJECT_SOURCE_DIR}/tests/support)
target_link_libraries(pgpc_process_test_support PUBLIC pgpc_run pgpc_rtps_validator yaml-cpp
                      GTest::gtest Threads::Threads)
target_compile_definitions(pgpc_process_test_support PRIVATE
  PGPC_SOURCE_DIR="${PROJECT_SOURCE_DIR}" PGPC_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
pgpc_warnings(pgpc_process_test_support)

# Building the tests builds what they run.
set(pgpc_process_test_programs gpc_offline)
foreach(program trajectory_planner gpc_controller drive_allocator plant_simulator recorder)
  if(TARGET ${program})
    list(APPEND pgpc_process_test_programs ${program})
  endif()
endforeach()

# The loop processes again, linked with the allocation counter (tests/support/malloc_counter.cpp,
# which interposes malloc and defines pgpc_loop_allocations(): run/loop_pass.hpp), into
# bin/counted/ under their own names, so that the launcher runs them with --bin bin/counted
# (LoopAllocation.*). gpc_offline and the recorder there are links to the shipped ones.
add_library(pgpc_loop_allocation_counter OBJECT ${PROJECT_SOURCE_DIR}/tests/support/malloc_counter.cpp)
target_include_directories(pgpc_loop_allocation_counter PRIVATE ${PROJECT_SOURCE_DIR}/components
                           ${PROJECT_SOURCE_DIR}/tests/support)
pgpc_warnings(pgpc_loop_allocation_counter)
set(pgpc_counted_bin ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/counted)
foreach(program trajectory_planner gpc_controller drive_allocator plant_simulator)
  get_target_property(sources ${program} SOURCES)
  get_target_property(source_dir ${program} SOURCE_DIR)
  get_target_property(libraries ${program} LINK_LIBRARIES)
  list(TRANSFORM sources PREPEND ${source_dir}/)
  add_executable(counted_${program} ${sources} $<TARGET_OBJECTS:pgpc_loop_allocation_counter>)
  target_link_libraries(counted_${program} PRIVATE ${libraries})
  set_target_properties(counted_${program} PROPERTIES OUTPUT_NAME ${program}
                        RUNTIME_OUTPUT_DIRECTORY ${pgpc_counted_bin})
  pgpc_warnings(counted_${program})
  list(APPEND pgpc_process_test_programs counted_${program})
endforeach()
file(MAKE_DIRECTORY ${pgpc_counted_bin})
foreach(program gpc_offline recorder)
  file(CREATE_LINK ../${program} ${pgpc_counted_bin}/${program} SYMBOLIC)
endforeach()

# Lockstep runs (deterministic whatever the load): may run in parallel with anything. The RTPS
# attack tests (rtps_attack*_test.cpp) use domains 150-159 and their UDP ports (7400 + 250 d ..
# 7429 + 250 d); the DDS Security tests (security_test.cpp) domains 200-219.
add_executable(pgpc_process_tests
  lockstep_test.cpp malformed_command_test.cpp bad_config_test.cpp two_hosts_test.cpp
  supervision_test.cpp rtps_attack_test.cpp security_test.cpp mcap_test.cpp
  loop_allocation_test.cpp)
# Realtime runs: their timing depends on the CPU being free, so ctest runs them alone.
add_executable(pgpc_realtime_tests realtime_test.cpp controller_kill_test.cpp durability_test.cpp
  rtps_attack_realtime_test.cpp lockstep_fifo_test.cpp)
foreach(target pgpc_process_tests pgpc_realtime_tests)
  target_link_libraries(${target} PRIVATE pgpc_process_test_support pgpc_dds GTest::gtest_main)
  target_compile_definitions(${target} PRIVATE
    PGPC_QOS_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/profiles.xml"
    PGPC_NODE_MODULES="${CMAKE_BINARY_DIR}/npm/node_modules")
  add_dependencies(${target} ${pgpc_process_test_programs})
  pgpc_warnings(${target})
endforeach()
gtest_discover_tests(pgpc_process_tests
  PROPERTIES LABELS integration TIMEOUT 120 ${pgpc_dds_test_environment}
  DISCOVERY_TIMEOUT 60)
# Their verdict depends on the wall clock of a shared machine: deploy/run test runs them
# (REALTIME_TESTS there) after the rest, one at a time, repeating a failed one up to 3 times.
gtest_discover_tests(pgpc_realtime_tests
  PROPERTIES LABELS integration TIMEOUT 120 RUN_SERIAL TRUE ${pgpc_dds_test_environment}
  DISCOVERY_TIMEOUT 60)

# The hardware deployment: hardware_bridge + drive_emulator (the launcher's stand_in), realtime
# over UDP, so run alone. Domain ids 180-189, UDP ports 47480-47489, one per test case.
if(TARGET hardware_bridge)
  add_executable(pgpc_hardware_tests hardware_test.cpp)
  target_link_libraries(pgpc_hardware_tests PRIVATE pgpc_process_test_support pgpc_dds
                        GTest::gtest_main)
  add_dependencies(pgpc_hardware_tests ${pgpc_process_test_programs} hardware_bridge drive_emulator)
  pgpc_warnings(pgpc_hardware_tests)
  gtest_discover_tests(pgpc_hardware_tests
    PROPERTIES LABELS integration TIMEOUT 120 RUN_SERIAL TRUE ${pgpc_dds_test_environment}
    DISCOVERY_TIMEOUT 60)
endif()
