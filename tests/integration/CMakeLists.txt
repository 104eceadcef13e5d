# Integration tests over real loopback DDS. Domain ids: the dds_* tests use 100-109 (one
# per test case, so they may run in parallel); other integration tests use other ranges.
file(GLOB PGPC_DDS_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/dds_*_test.cpp)
add_executable(pgpc_dds_tests ${PGPC_DDS_TESTS})
target_link_libraries(pgpc_dds_tests PRIVATE pgpc_dds pgpc_test_support GTest::gtest GTest::gmock
                      GTest::gtest_main)
target_compile_definitions(pgpc_dds_tests PRIVATE
  PGPC_QOS_FILE="${PROJECT_SOURCE_DIR}/deploy/qos/profiles.xml")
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
