# tests/sim need MuJoCo (target tec::sim, defined by the top-level CMakeLists when found).
if(TARGET tec_sim)
  set(TEC_TEST_EXTRA_LIBS tec::sim)
else()
  set(TEC_TEST_SKIP ON)
  message(STATUS "tec: tests/sim skipped (MuJoCo not found)")
endif()
