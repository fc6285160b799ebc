cmake_minimum_required(VERSION 3.21)
project(tec VERSION 0.1.0
        DESCRIPTION "Tactile ergodic control: diffusion on point clouds and conformal geometric algebra"
        LANGUAGES CXX)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

option(TEC_BUILD_TESTS "Build tec's unit tests" ${PROJECT_IS_TOP_LEVEL})
option(TEC_BUILD_EXAMPLES "Build tec's examples and command-line tools" ${PROJECT_IS_TOP_LEVEL})
option(TEC_BUILD_BENCHMARKS "Build tec's benchmark binaries" ${PROJECT_IS_TOP_LEVEL})

find_package(Eigen3 3.4 REQUIRED CONFIG)
find_package(spectra 1.0 REQUIRED CONFIG)
find_package(nanoflann REQUIRED CONFIG)

# ---- the library: header-only, no optimisation flags forced on users --------------------
add_library(tec INTERFACE)
add_library(tec::tec ALIAS tec)
target_compile_features(tec INTERFACE cxx_std_20)
target_include_directories(tec INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(tec INTERFACE Eigen3::Eigen Spectra::Spectra nanoflann::nanoflann)

# ---- install + export: find_package(tec CONFIG) -> tec::tec --------------------------------
set(TEC_CMAKE_DIR ${CMAKE_INSTALL_DATADIR}/tec/cmake)
install(TARGETS tec EXPORT tecTargets)
install(DIRECTORY include/tec DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        PATTERN "sim" EXCLUDE)
install(DIRECTORY include/tec/sim DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/tec OPTIONAL)
install(DIRECTORY data/ DESTINATION ${CMAKE_INSTALL_DATADIR}/tec/data)
install(EXPORT tecTargets NAMESPACE tec:: DESTINATION ${TEC_CMAKE_DIR})
configure_package_config_file(cmake/tecConfig.cmake.in
  ${PROJECT_BINARY_DIR}/tecConfig.cmake INSTALL_DESTINATION ${TEC_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/tecConfigVersion.cmake
  COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
install(FILES ${PROJECT_BINARY_DIR}/tecConfig.cmake ${PROJECT_BINARY_DIR}/tecConfigVersion.cmake
        DESTINATION ${TEC_CMAKE_DIR})

# ---- where the bundled data lives, for tests/examples/benchmarks built in this tree -------
set(TEC_DATA_DIR ${PROJECT_SOURCE_DIR}/data)

# Flags for everything this repository builds itself (never the interface target).
add_library(tec_dev_flags INTERFACE)
target_compile_options(tec_dev_flags INTERFACE -Wall -Wextra -Wpedantic)
target_compile_definitions(tec_dev_flags INTERFACE TEC_DATA_DIR="${TEC_DATA_DIR}")

if(TEC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TEC_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(TEC_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
