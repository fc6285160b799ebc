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
find_package(Threads REQUIRED)   # std::thread in tec/spectral/detail/worker_team.hpp

# ---- the library: header-only, no optimisation flags forced on users --------------------
add_library(tec INTERFACE)
add_library(tec::tec ALIAS tec)
target_compile_features(tec INTERFACE cxx_std_20)
target_include_directories(tec INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(tec INTERFACE Eigen3::Eigen Spectra::Spectra nanoflann::nanoflann Threads::Threads)

# ---- optional compiled part: tec::compiled (docs/build-time.md) ---------------------------
# Explicit instantiations, for double and float, of the templates that dominate a user's
# build (Laplacian, eigenbasis, heat integrator, PLY, kd-tree, CGA fits, the explorer, chain
# kinematics and the impedance law for 6/7/Dynamic joints). Linking tec::compiled
# defines TEC_COMPILED, which makes the module headers declare them extern template. In src/
# (not include/): these are the only translation units of the library itself.
option(TEC_BUILD_COMPILED "Build and install tec::compiled (explicit instantiations of the heavy templates)" ON)
if(TEC_BUILD_COMPILED)
  file(GLOB tec_compiled_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/*.cpp)
  add_library(tec_compiled STATIC ${tec_compiled_sources})
  add_library(tec::compiled ALIAS tec_compiled)
  set_target_properties(tec_compiled PROPERTIES EXPORT_NAME compiled OUTPUT_NAME tec_compiled
                        POSITION_INDEPENDENT_CODE ON)
  target_link_libraries(tec_compiled PUBLIC tec)
  target_compile_definitions(tec_compiled INTERFACE TEC_COMPILED=1)
  # Optimised whatever the build type (the user's -O0 debug build still gets fast kernels).
  if(NOT CMAKE_BUILD_TYPE OR CMAKE_BUILD_TYPE STREQUAL "Debug")
    target_compile_options(tec_compiled PRIVATE -O2)
  endif()
  target_compile_options(tec_compiled PRIVATE -Wall -Wextra -Wpedantic)
endif()

# ---- install + export: find_package(tec CONFIG) -> tec::tec --------------------------------
set(TEC_CMAKE_DIR ${CMAKE_INSTALL_DATADIR}/tec/cmake)
install(TARGETS tec EXPORT tecTargets)
if(TEC_BUILD_COMPILED)
  install(TARGETS tec_compiled EXPORT tecTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
endif()
install(DIRECTORY include/tec DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        PATTERN "sim" EXCLUDE PATTERN "urdf.hpp" EXCLUDE)
install(DIRECTORY include/tec/sim DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/tec OPTIONAL)
install(DIRECTORY data/ DESTINATION ${CMAKE_INSTALL_DATADIR}/tec/data)
# The guides (docs/*.md, e.g. docs/bring-your-own-robot.md) next to the package: share/doc/tec.
install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR} FILES_MATCHING PATTERN "*.md")
install(EXPORT tecTargets NAMESPACE tec:: DESTINATION ${TEC_CMAKE_DIR})
configure_package_config_file(cmake/tecConfig.cmake.in
  ${PROJECT_BINARY_DIR}/tecConfig.cmake INSTALL_DESTINATION ${TEC_CMAKE_DIR})
# Header-only, the package fits any architecture; with tec::compiled it holds a library.
set(tec_arch_independent ARCH_INDEPENDENT)
if(TEC_BUILD_COMPILED)
  set(tec_arch_independent "")
endif()
write_basic_package_version_file(${PROJECT_BINARY_DIR}/tecConfigVersion.cmake
  COMPATIBILITY SameMinorVersion ${tec_arch_independent})
install(FILES ${PROJECT_BINARY_DIR}/tecConfig.cmake ${PROJECT_BINARY_DIR}/tecConfigVersion.cmake
        DESTINATION ${TEC_CMAKE_DIR})

# ---- optional: the MuJoCo simulator parts (include/tec/sim/, target tec::sim) ------------
# tec::tec never depends on MuJoCo; tec::sim = tec::tec + mujoco::mujoco for the users who
# include <tec/sim/...>. Debian's mujoco config (libmujoco-dev 2.2.2) lists
# /usr/include/libqhull_r/ as an include directory, so libqhull-dev must be installed too.
option(TEC_WITH_MUJOCO "Build the MuJoCo simulator parts (tec::sim) when MuJoCo is found" ON)
set(TEC_HAVE_MUJOCO OFF)
if(TEC_WITH_MUJOCO)
  find_package(mujoco QUIET CONFIG)
  if(mujoco_FOUND AND TARGET mujoco::mujoco)
    set(TEC_HAVE_MUJOCO ON)
    # The packaging trap: a missing include directory (libqhull-dev not installed) would fail
    # CMake's generate step for every target linking mujoco::mujoco.
    get_target_property(tec_mujoco_includes mujoco::mujoco INTERFACE_INCLUDE_DIRECTORIES)
    foreach(dir IN LISTS tec_mujoco_includes)
      if(NOT EXISTS "${dir}")
        set(TEC_HAVE_MUJOCO OFF)
        message(STATUS "tec: MuJoCo's CMake config names the missing include directory ${dir} "
                       "(Debian: apt-get install libqhull-dev); tec::sim is skipped")
      endif()
    endforeach()
  else()
    message(STATUS "tec: MuJoCo not found (Debian: apt-get install libmujoco-dev libqhull-dev); "
                   "tec::sim, its tests and the simulated demo are skipped")
  endif()
endif()
if(TEC_HAVE_MUJOCO)
  message(STATUS "tec: MuJoCo ${mujoco_VERSION} found: building tec::sim")
  add_library(tec_sim INTERFACE)
  add_library(tec::sim ALIAS tec_sim)
  set_target_properties(tec_sim PROPERTIES EXPORT_NAME sim)
  target_link_libraries(tec_sim INTERFACE tec mujoco::mujoco)
  # Where the shipped MJCF scenes are (tec::sim::default_scenes_dir()).
  target_compile_definitions(tec_sim INTERFACE
    "TEC_SIM_SCENES_DIR=\"$<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/data/scenes>$<INSTALL_INTERFACE:$<INSTALL_PREFIX>/${CMAKE_INSTALL_DATADIR}/tec/scenes>\"")
  install(TARGETS tec_sim EXPORT tecSimTargets)
  install(EXPORT tecSimTargets NAMESPACE tec:: DESTINATION ${CMAKE_INSTALL_DATADIR}/tec/cmake)
endif()
install(DIRECTORY data/scenes/ DESTINATION ${CMAKE_INSTALL_DATADIR}/tec/scenes)

# ---- optional: the URDF loader (include/tec/robot/urdf.hpp, target tec::urdf) --------------
# tec::tec never depends on urdfdom; tec::urdf = tec::tec + urdfdom's model parser for the
# users who include <tec/robot/urdf.hpp> (Debian: liburdfdom-dev).
option(TEC_WITH_URDF "Build the URDF loader (tec::urdf) when urdfdom is found" ON)
set(TEC_HAVE_URDF OFF)
if(TEC_WITH_URDF)
  find_package(urdfdom QUIET CONFIG)
  if(urdfdom_FOUND AND TARGET urdfdom::urdfdom_model)
    set(TEC_HAVE_URDF ON)
  else()
    message(STATUS "tec: urdfdom not found (Debian: apt-get install liburdfdom-dev); tec::urdf and its tests are skipped")
  endif()
endif()
if(TEC_HAVE_URDF)
  message(STATUS "tec: urdfdom found: building tec::urdf")
  add_library(tec_urdf INTERFACE)
  add_library(tec::urdf ALIAS tec_urdf)
  set_target_properties(tec_urdf PROPERTIES EXPORT_NAME urdf)
  target_link_libraries(tec_urdf INTERFACE tec urdfdom::urdfdom_model)
  install(TARGETS tec_urdf EXPORT tecUrdfTargets)
  install(EXPORT tecUrdfTargets NAMESPACE tec:: DESTINATION ${TEC_CMAKE_DIR})
  install(FILES include/tec/robot/urdf.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/tec/robot)
endif()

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
# The sim/ headers compile alone too (needs MuJoCo; the main header check skips sim/).
if(TEC_BUILD_TESTS AND TEC_HAVE_MUJOCO)
  file(GLOB tec_sim_headers CONFIGURE_DEPENDS RELATIVE ${PROJECT_SOURCE_DIR}/include
       ${PROJECT_SOURCE_DIR}/include/tec/sim/*.hpp)
  set(sim_header_units "")
  foreach(header IN LISTS tec_sim_headers)
    string(MAKE_C_IDENTIFIER ${header} unit)
    set(unit_file ${PROJECT_BINARY_DIR}/sim_header_units/${unit}.cpp)
    file(CONFIGURE OUTPUT ${unit_file} CONTENT "#include <${header}>\n#include <${header}>\n")
    list(APPEND sim_header_units ${unit_file})
  endforeach()
  if(sim_header_units)
    add_library(tec_sim_header_check OBJECT ${sim_header_units})
    target_link_libraries(tec_sim_header_check PRIVATE tec::sim tec_dev_flags)
    target_compile_options(tec_sim_header_check PRIVATE -Werror)
  endif()
endif()
if(TEC_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(TEC_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()

# ---- optional: the Python module `tec` (python/, Debian: pybind11-dev python3-dev) ---------
# Built where pybind11 and CPython are found; installed into <prefix>/lib/python3/dist-packages
# (prefix /usr) or <prefix>/lib/python3.X/dist-packages (other prefixes, e.g. /usr/local).
option(TEC_BUILD_PYTHON "Build the Python module tec (python/) when pybind11 and Python 3 are found" ON)
if(TEC_BUILD_PYTHON)
  add_subdirectory(python)
endif()
