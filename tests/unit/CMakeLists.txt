file(GLOB PGPC_UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(pgpc_unit_tests ${PGPC_UNIT_TESTS})
target_link_libraries(pgpc_unit_tests PRIVATE pgpc_offline pgpc_sample_loop pgpc_drive_protocol pgpc_drive_emulator
                      pgpc_rtps_validator pgpc_crypto_cache pgpc_mcap pgpc_test_support GTest::gtest
                      GTest::gtest_main)
target_compile_definitions(pgpc_unit_tests PRIVATE PGPC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
pgpc_warnings(pgpc_unit_tests)
gtest_discover_tests(pgpc_unit_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
