cmake_minimum_required(VERSION 3.22)
project(parallel_gpc VERSION 0.1.0 LANGUAGES CXX)

# Predictive path control for redundant parallel robots (Belda, GPC), as DDS components.
# Layout: idl/ (topic types), components/ (libraries and executables), deploy/, config/, tests/.

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(PGPC_SANITIZE "Build with address and undefined-behaviour sanitizers" OFF)
option(PGPC_WERROR "Treat warnings as errors" ON)
option(PGPC_BUILD_DDS "Build the DDS components (needs Fast DDS and fastddsgen)" ON)
option(PGPC_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)

# Warning set of STYLE.md (ros2_control's). Applied to our targets only, not to generated code.
set(PGPC_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wsign-conversion
    -Wold-style-cast -Wnon-virtual-dtor -Woverloaded-virtual)
if(PGPC_WERROR)
  list(APPEND PGPC_WARNINGS -Werror)
endif()

if(PGPC_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)

function(pgpc_warnings target)
  target_compile_options(${target} PRIVATE ${PGPC_WARNINGS})
endfunction()

# The drive link's pre-shared key (deploy/keys/drive_link.key, 0600, never committed): made at
# configure time if missing, so that the shipped configs and the tests find it (deploy/run
# makes it too).
execute_process(COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/deploy/drive_link_key
                RESULT_VARIABLE pgpc_key_result)
if(NOT pgpc_key_result EQUAL 0)
  message(FATAL_ERROR "deploy/drive_link_key failed: the drive link has no key")
endif()

add_subdirectory(components)

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
