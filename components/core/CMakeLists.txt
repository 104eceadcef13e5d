# pgpc_core: the mathematics. Pure C++17 and Eigen (yaml-cpp only in config loading);
# no DDS header, no I/O in any per-sample path.
file(GLOB PGPC_CORE_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/config/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/robot/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/trajectory/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/control/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/sim/*.cpp)
add_library(pgpc_core STATIC ${PGPC_CORE_SOURCES})
target_include_directories(pgpc_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pgpc_core PUBLIC Eigen3::Eigen yaml-cpp)
set_target_properties(pgpc_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
pgpc_warnings(pgpc_core)
