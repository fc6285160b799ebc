# Benchmark binaries: benchmarks/<name>.cpp -> executable <name>. Each takes an output
# folder, writes CSV + plots there, and prints a table with the baseline beside each row.
# Their options follow the tools' conventions (bench_cli.hpp, docs/cli.md): CLI11 and
# nlohmann-json, Debian's libcli11-dev and nlohmann-json3-dev (header-only).
find_package(CLI11 QUIET CONFIG)
find_package(nlohmann_json QUIET CONFIG)
if(NOT TARGET CLI11::CLI11 OR NOT TARGET nlohmann_json::nlohmann_json)
  message(STATUS "tec: the benchmarks skipped: CLI11 or nlohmann_json not found "
                 "(Debian: libcli11-dev nlohmann-json3-dev)")
  return()
endif()
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(NOT TEC_BUILD_COMPILED)
  list(FILTER bench_sources EXCLUDE REGEX "/build_time\\.cpp$")   # compares with tec::compiled
endif()
foreach(source IN LISTS bench_sources)
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE tec::tec tec_dev_flags CLI11::CLI11 nlohmann_json::nlohmann_json)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/examples)
endforeach()

# build_time compiles benchmarks/build_time/*_user.cpp itself, with the configured compiler and
# the dependencies' include directories, and links the compiled variant against tec::compiled.
if(TEC_BUILD_COMPILED)
  set(tec_bt_includes "")
  foreach(dep Eigen3::Eigen Spectra::Spectra nanoflann::nanoflann)
    get_target_property(dirs ${dep} INTERFACE_INCLUDE_DIRECTORIES)
    foreach(d IN LISTS dirs)
      if(d AND NOT d IN_LIST CMAKE_CXX_IMPLICIT_INCLUDE_DIRECTORIES AND NOT d STREQUAL "/usr/include")
        string(APPEND tec_bt_includes " -I${d}")
      endif()
    endforeach()
  endforeach()
  file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/build_time_config.hpp CONTENT
"#pragma once
#define TEC_BUILD_TIME_CXX \"${CMAKE_CXX_COMPILER}\"
#define TEC_BUILD_TIME_TEC_INCLUDE \"${PROJECT_SOURCE_DIR}/include\"
#define TEC_BUILD_TIME_INCLUDES \"${tec_bt_includes}\"
#define TEC_BUILD_TIME_LIBRARY \"$<TARGET_FILE:tec_compiled>\"
#define TEC_BUILD_TIME_SOURCES \"${CMAKE_CURRENT_SOURCE_DIR}/build_time\"
")
  target_include_directories(build_time PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
  add_dependencies(build_time tec_compiled)
  # The fixed user TU, built once with tec::compiled (seconds, not minutes), so that it keeps
  # compiling and every extern template declaration has its definition in the library.
  add_executable(build_time_explore_user ${CMAKE_CURRENT_SOURCE_DIR}/build_time/explore_user.cpp)
  target_link_libraries(build_time_explore_user PRIVATE tec::compiled tec_dev_flags)
endif()

# The benchmarks' command-line contract (bench_cli.hpp, docs/cli.md "The benchmark binaries"):
# a bad option exits with 2 and names the option and the value, before any work and without
# making the output folder.
if(TEC_BUILD_TESTS AND COMMAND tec_tool_test)
  set(tec_bench_bad ${CMAKE_CURRENT_BINARY_DIR}/cli-tests/bad)
  function(tec_bench_rejects exe name expect)
    tec_tool_test(${exe} $<TARGET_FILE:${exe}> "${name}" CODE 2 EXPECT "${expect}" ABSENT ${tec_bench_bad} ARGS ${ARGN})
  endfunction()
  tec_bench_rejects(make_scans "--seed 3e9" "make_scans: --seed expects a whole number in .1, [0-9]+., got '3e9'"
                    ${tec_bench_bad} --seed 3e9)
  tec_bench_rejects(make_scans "no output folder" "OUT is required")
  tec_bench_rejects(fig4_eigenbasis "--sizes with a bad item" "--sizes expects a whole number in .100, 2000000., got 'x'"
                    ${tec_bench_bad} --sizes 2996,x)
  tec_bench_rejects(table1_laplacian "REPEATS below 7" "REPEATS = 3 is outside .7, 1000." ${tec_bench_bad} 3)
  tec_bench_rejects(large_surfaces "--noise nan" "--noise expects a finite number in .0, 10., got 'nan'"
                    ${tec_bench_bad} --noise nan)
  tec_bench_rejects(control "an unknown option" "not expected: --bogus" ${tec_bench_bad} --bogus)
  if(TARGET build_time)
    tec_bench_rejects(build_time "--reference-include without tec/" "--reference-include '/nonexistent' has no tec/tec.hpp"
                      ${tec_bench_bad} --reference-include /nonexistent)
  endif()
  tec_bench_rejects(exploration_sweep "a study option in scan mode" "--quick applies to the study only"
                    ${tec_bench_bad} --scans --quick)
  tec_bench_rejects(exploration_sweep "a scan option in the study" "--lookahead applies to scan mode only"
                    ${tec_bench_bad} --lookahead 8)
  tec_bench_rejects(exploration_sweep "--lookahead out of range" "--lookahead = 65 is outside .0, 64."
                    ${tec_bench_bad} --scans --lookahead 65)
  tec_bench_rejects(exploration_sweep "--radius before any --ply" "--radius must follow a --ply FILE"
                    ${tec_bench_bad} --radius 5 --scans)
  tec_bench_rejects(exploration_sweep "--ply missing" "--ply '.*no_such.ply': no such file"
                    ${tec_bench_bad} --ply ${CMAKE_CURRENT_BINARY_DIR}/no_such.ply)
  tec_tool_test(exploration_step $<TARGET_FILE:exploration_step> "--help" CODE 0
                EXPECT "Usage: exploration_step .OPTIONS. OUT|--ticks N=500|Exit codes: 0 success" ARGS --help)
endif()
