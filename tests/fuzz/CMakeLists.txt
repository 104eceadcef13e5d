# libFuzzer harnesses: a build of their own with clang (libFuzzer needs it), separate from the
# main (GCC) build; deploy/run fuzz configures it as
#   cmake -S tests/fuzz -B build-fuzz -DCMAKE_CXX_COMPILER=clang++-14
# Each harness is <name>_fuzz.cpp, built into build-fuzz/<name>_fuzz with
# -fsanitize=fuzzer,address,undefined, and runs from the seed corpus corpus/<name>/ (committed;
# deploy/run keeps what the fuzzer finds in build-fuzz/corpus/<name>/, never in the tree).
cmake_minimum_required(VERSION 3.22)
project(pgpc_fuzz LANGUAGES CXX)

if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "tests/fuzz needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++-14")
endif()
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)

set(PGPC_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../..)
# The project's warning set (STYLE.md), and the sanitizers on the code under test too.
set(PGPC_FUZZ_FLAGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wsign-conversion
    -Wold-style-cast -Werror -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all
    -fno-omit-frame-pointer)

# add_fuzzer(NAME SOURCES...): NAME_fuzz.cpp plus the sources it exercises.
function(add_fuzzer name)
  add_executable(${name}_fuzz ${name}_fuzz.cpp ${ARGN})
  target_include_directories(${name}_fuzz PRIVATE ${PGPC_ROOT}/components)
  target_compile_options(${name}_fuzz PRIVATE ${PGPC_FUZZ_FLAGS})
  target_link_options(${name}_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
endfunction()

add_fuzzer(rtps_validator ${PGPC_ROOT}/components/dds/rtps_validator.cpp)

# The YAML config loaders (robot, trajectory, controller, plant, deploy) over the core sources.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
# Only the loaders and what they check with (the model, the trajectory), not the controller's
# or the plant's numerics: this build is part of deploy/run test's time.
file(GLOB PGPC_FUZZ_CORE_SOURCES
     ${PGPC_ROOT}/components/core/config/*.cpp ${PGPC_ROOT}/components/core/robot/*.cpp
     ${PGPC_ROOT}/components/core/trajectory/*.cpp)
list(APPEND PGPC_FUZZ_CORE_SOURCES ${PGPC_ROOT}/components/core/control/controller_config.cpp
     ${PGPC_ROOT}/components/core/sim/plant_config.cpp)
add_fuzzer(config ${PGPC_FUZZ_CORE_SOURCES})
target_include_directories(config_fuzz PRIVATE ${PGPC_ROOT}/components/core)
target_link_libraries(config_fuzz PRIVATE Eigen3::Eigen yaml-cpp)
target_compile_definitions(config_fuzz PRIVATE PGPC_ROOT_DIR="${PGPC_ROOT}")

# The drive protocol's decoders and the MAC (pure C++ over bytes and libcrypto).
find_package(OpenSSL REQUIRED)
set(PGPC_DRIVE_PROTOCOL ${PGPC_ROOT}/components/drive_protocol)
add_fuzzer(drive_protocol ${PGPC_DRIVE_PROTOCOL}/frames.cpp ${PGPC_DRIVE_PROTOCOL}/crc32.cpp
           ${PGPC_DRIVE_PROTOCOL}/sequence.cpp ${PGPC_DRIVE_PROTOCOL}/session.cpp
           ${PGPC_DRIVE_PROTOCOL}/drive_client.cpp ${PGPC_DRIVE_PROTOCOL}/drive_state_machine.cpp
           ${PGPC_DRIVE_PROTOCOL}/fault_codes.cpp ${PGPC_DRIVE_PROTOCOL}/udp_socket.cpp)
target_link_libraries(drive_protocol_fuzz PRIVATE OpenSSL::Crypto)
