# Google Benchmark programs: `deploy/run bench` runs every *_bench and writes results/bench/.
find_package(benchmark REQUIRED)
add_executable(core_bench core_bench.cpp)
target_link_libraries(core_bench PRIVATE pgpc_core benchmark::benchmark)
target_compile_definitions(core_bench PRIVATE PGPC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
pgpc_warnings(core_bench)
