# Benchmark binaries: benchmarks/<name>.cpp -> executable <name>. Each takes an output
# folder, writes CSV + plots there, and prints a table with the baseline beside each row.
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(NOT TEC_BUILD_COMPILED)
  list(FILTER bench_sources EXCLUDE REGEX "/build_time\\.cpp$")   # compares with tec::compiled
endif()
foreach(source IN LISTS bench_sources)
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE tec::tec tec_dev_flags)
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
