# Core: pure C++ and Eigen, no DDS, no I/O in the per-sample path.
add_subdirectory(core)
# What every process of a run shares, no DDS: set-up from the deploy file, the run log and
# summary, run info, percentiles and the stats files.
add_subdirectory(run)
# The whole loop in one process, no DDS: the reference for the distributed system.
add_subdirectory(offline)
# The drive link (no DDS): the wire protocol library and the drive emulator process.
add_subdirectory(drive_protocol)
add_subdirectory(drive_emulator)
# The sample-clock owner's loop over a drive backend (its DDS ports only with PGPC_BUILD_DDS).
add_subdirectory(loop)
# The MCAP writer (no DDS) and the topic types' MCAP schemas (the recorder's run.mcap).
add_subdirectory(mcap)
# The RTPS datagram validator (dds/rtps_validator.*): pure C++ over bytes, no Fast DDS, so the
# unit tests and the fuzzer build it without DDS; pgpc_dds runs it on every UDP datagram.
add_library(pgpc_rtps_validator STATIC dds/rtps_validator.cpp)
target_include_directories(pgpc_rtps_validator PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
set_target_properties(pgpc_rtps_validator PROPERTIES POSITION_INDEPENDENT_CODE ON)
pgpc_warnings(pgpc_rtps_validator)

# DDS Security's session-key cache (dds/crypto_cache.*): OpenSSL and libdl only, no Fast DDS,
# so the unit tests and the sanitizer build test it; pgpc_dds links it, and every executable that
# links pgpc_dds defines the two OpenSSL functions libfastrtps then binds to (the header says
# how). --undefined keeps its archive member in every such executable even if nothing else
# referred to it.
find_package(OpenSSL REQUIRED)
add_library(pgpc_crypto_cache STATIC dds/crypto_cache.cpp)
target_include_directories(pgpc_crypto_cache PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pgpc_crypto_cache PUBLIC OpenSSL::Crypto ${CMAKE_DL_LIBS})
target_link_options(pgpc_crypto_cache INTERFACE "LINKER:--undefined=EVP_PKEY_new_mac_key")
set_target_properties(pgpc_crypto_cache PROPERTIES POSITION_INDEPENDENT_CODE ON)
pgpc_warnings(pgpc_crypto_cache)

if(PGPC_BUILD_DDS)
  # Topic types (generated from idl/ at build time) and the shared DDS glue.
  add_subdirectory(dds)
  foreach(component trajectory_planner gpc_controller drive_allocator plant_simulator recorder
                    hardware_bridge)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${component}/CMakeLists.txt)
      add_subdirectory(${component})
    endif()
  endforeach()
endif()
