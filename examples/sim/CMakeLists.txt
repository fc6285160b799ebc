# The closed loop on MuJoCo (needs tec::sim, i.e. Debian's libmujoco-dev + libqhull-dev).
if(NOT TARGET tec_sim)
  message(STATUS "tec: examples/sim (tec-clean, the simulated cleaning demo) skipped: MuJoCo not found")
  return()
endif()
add_executable(tec-clean tec-clean.cpp)
target_link_libraries(tec-clean PRIVATE tec::sim tec_dev_flags)
target_include_directories(tec-clean PRIVATE ${PROJECT_SOURCE_DIR}/benchmarks)
