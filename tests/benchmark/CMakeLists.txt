# Google Benchmark programs: `deploy/run bench` runs every *_bench and writes results/bench/.
find_package(benchmark REQUIRED)
add_executable(core_bench core_bench.cpp)
target_link_libraries(core_bench PRIVATE pgpc_core benchmark::benchmark)
# The header-only test helpers (the central-difference reference); not the malloc counter.
target_include_directories(core_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../support)
target_compile_definitions(core_bench PRIVATE PGPC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
pgpc_warnings(core_bench)

# A fixed number of calls of one workload, for instruction counts under callgrind (core_counts.sh).
add_executable(core_counts core_counts.cpp)
target_link_libraries(core_counts PRIVATE pgpc_core)
target_include_directories(core_counts PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../support)
target_compile_definitions(core_counts PRIVATE PGPC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
pgpc_warnings(core_counts)

# The sample loop's transport floor: the same three-process chain over raw loopback UDP
# (udp_chain.cpp says how), run beside the DDS loop by loop_floor.py (`deploy/run bench loop`).
add_executable(udp_chain udp_chain.cpp)
target_link_libraries(udp_chain PRIVATE pgpc_run)
pgpc_warnings(udp_chain)
# A cheap check that udp_chain's three processes run and write valid JSON (200 samples at
# Ts = 10 ms, about 3 s). No time is judged; not in the realtime set (deploy/run's REALTIME_TESTS).
find_program(PGPC_BENCH_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
add_test(NAME UdpChain.RunsThreeProcessesAndWritesValidJson
         COMMAND ${PGPC_BENCH_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/udp_chain_test.py
                 ${CMAKE_BINARY_DIR}/bin)
set_tests_properties(UdpChain.RunsThreeProcessesAndWritesValidJson PROPERTIES
                     LABELS benchmark TIMEOUT 60)

# DDS Security's session-key derivation with and without the crypto cache (dds/crypto_cache.hpp).
find_package(OpenSSL REQUIRED)
add_executable(dds_bench dds_bench.cpp)
target_link_libraries(dds_bench PRIVATE pgpc_crypto_cache benchmark::benchmark
                      ${CMAKE_DL_LIBS})
pgpc_warnings(dds_bench)
