# Topic types and the shared DDS glue.
#
#   pgpc_idl  C++ generated from idl/*.idl by fastddsgen at build time (never committed). Built
#             without our warning flags; its include dir is SYSTEM so its headers do not trip
#             -Werror in our code.
#   pgpc_dds  participant, typed endpoints, signals, logging, status, the validating UDP
#             transport. Public headers include no Fast DDS header (only the generated type
#             headers, which need fastcdr alone); the DDS entities live behind pimpl in the .cpp
#             files. The RTPS validator itself is pgpc_rtps_validator, and DDS Security's
#             session-key cache (crypto_cache.hpp) pgpc_crypto_cache (components/CMakeLists.txt),
#             both built without DDS for the unit tests, the fuzzer and the sanitizer build.

find_package(fastcdr REQUIRED)
find_package(fastrtps 2.9 REQUIRED)
find_program(FASTDDSGEN_EXECUTABLE fastddsgen REQUIRED)
find_package(Threads REQUIRED)

set(PGPC_IDL_DIR ${PROJECT_SOURCE_DIR}/idl)
set(PGPC_IDL_GENERATED_DIR ${CMAKE_BINARY_DIR}/generated/idl)

# Files with structs give <name>.h/.cxx and <name>PubSubTypes.h/.cxx; topic_bounds holds only
# constants and gives <name>.h/.cxx.
set(PGPC_IDL_TYPE_FILES reference drive_state generalized_force drive_command component_status)
set(PGPC_IDL_CONSTANT_FILES topic_bounds)

set(pgpc_idl_inputs)
set(pgpc_idl_outputs)
set(pgpc_idl_sources)
foreach(name IN LISTS PGPC_IDL_TYPE_FILES PGPC_IDL_CONSTANT_FILES)
  list(APPEND pgpc_idl_inputs ${PGPC_IDL_DIR}/${name}.idl)
  list(APPEND pgpc_idl_outputs ${PGPC_IDL_GENERATED_DIR}/${name}.h
       ${PGPC_IDL_GENERATED_DIR}/${name}.cxx)
  list(APPEND pgpc_idl_sources ${PGPC_IDL_GENERATED_DIR}/${name}.cxx)
endforeach()
foreach(name IN LISTS PGPC_IDL_TYPE_FILES)
  list(APPEND pgpc_idl_outputs ${PGPC_IDL_GENERATED_DIR}/${name}PubSubTypes.h
       ${PGPC_IDL_GENERATED_DIR}/${name}PubSubTypes.cxx)
  list(APPEND pgpc_idl_sources ${PGPC_IDL_GENERATED_DIR}/${name}PubSubTypes.cxx)
endforeach()

# One fastddsgen run for all files (about 3 s). -replace: without it stale files are kept.
add_custom_command(
  OUTPUT ${pgpc_idl_outputs}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${PGPC_IDL_GENERATED_DIR}
  COMMAND ${FASTDDSGEN_EXECUTABLE} -replace -I ${PGPC_IDL_DIR} -d ${PGPC_IDL_GENERATED_DIR}
          ${pgpc_idl_inputs}
  DEPENDS ${pgpc_idl_inputs}
  WORKING_DIRECTORY ${CMAKE_BINARY_DIR}
  COMMENT "fastddsgen: generating topic types from idl/*.idl"
  VERBATIM)

add_library(pgpc_idl STATIC ${pgpc_idl_sources})
target_include_directories(pgpc_idl SYSTEM PUBLIC ${PGPC_IDL_GENERATED_DIR})
target_link_libraries(pgpc_idl PUBLIC fastcdr fastrtps)
set_target_properties(pgpc_idl PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(pgpc_dds STATIC
  clock.cpp
  log.cpp
  shutdown.cpp
  participant.cpp
  validating_transport.cpp
  endpoint.cpp
  topics.cpp
  status_publisher.cpp
  status_readers.cpp)
# Consumers include "dds/participant.hpp" etc., as core's headers are "robot/...".
target_include_directories(pgpc_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
# pgpc_core for config/timing_mode.hpp (TopicTraits<T>::profile); nothing of core is linked in.
# pgpc_crypto_cache (components/CMakeLists.txt): the session-key cache libfastrtps binds to.
target_link_libraries(pgpc_dds PUBLIC pgpc_idl pgpc_rtps_validator pgpc_crypto_cache pgpc_core
                      fastrtps fastcdr PRIVATE Threads::Threads)
# Debian's libfastrtps 2.9.1 is built with DDS Security, but its installed headers do not define
# HAVE_SECURITY: without it DomainParticipantListener lacks onParticipantAuthentication and its
# vtable would not be the library's (participant.cpp derives one).
target_compile_definitions(pgpc_dds PRIVATE HAVE_SECURITY=1)
pgpc_warnings(pgpc_dds)

# pgpc_node: what every component executable shares (command line, start-up handshake, the
# READY wait, pgpc/status watching, stats file), so that each main() is short glue. The stats
# file and its percentiles are pgpc_run's.
add_library(pgpc_node STATIC node.cpp)
target_link_libraries(pgpc_node PUBLIC pgpc_dds pgpc_core pgpc_run PRIVATE Threads::Threads)
pgpc_warnings(pgpc_node)
