# pgpc_mcap: the project's own MCAP writer (mcap_writer.hpp describes the layout). Pure C++ and
# POSIX, no DDS, so the unit tests build it everywhere.
add_library(pgpc_mcap STATIC mcap_writer.cpp)
target_include_directories(pgpc_mcap PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
pgpc_warnings(pgpc_mcap)

# pgpc_mcap_schemas: generated/mcap/topic_schemas.hpp, the omgidl schema text of each topic type
# (idl/*.idl with includes inlined and constants folded, idl_schemas.py), for the recorder.
find_program(PGPC_PYTHON3 NAMES python3 REQUIRED)
set(PGPC_MCAP_GENERATED_DIR ${CMAKE_BINARY_DIR}/generated/mcap)
file(GLOB pgpc_mcap_idl_files CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/idl/*.idl)
add_custom_command(
  OUTPUT ${PGPC_MCAP_GENERATED_DIR}/mcap/topic_schemas.hpp
  COMMAND ${PGPC_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/idl_schemas.py
          --out ${PGPC_MCAP_GENERATED_DIR}/mcap/topic_schemas.hpp ${PROJECT_SOURCE_DIR}/idl
          reference drive_state generalized_force drive_command component_status
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/idl_schemas.py ${pgpc_mcap_idl_files}
  COMMENT "idl_schemas.py: MCAP schemas of the topic types"
  VERBATIM)
add_custom_target(pgpc_mcap_schemas_generate DEPENDS ${PGPC_MCAP_GENERATED_DIR}/mcap/topic_schemas.hpp)
add_library(pgpc_mcap_schemas INTERFACE)
target_include_directories(pgpc_mcap_schemas INTERFACE ${PGPC_MCAP_GENERATED_DIR})
add_dependencies(pgpc_mcap_schemas pgpc_mcap_schemas_generate)
