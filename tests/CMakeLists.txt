# One test executable per file (tests/<module>/<name>.cpp -> test_<module>_<name>), one
# ctest entry per Catch2 test case. Warnings are errors here, never on the tec interface target.
find_package(Catch2 2.13 REQUIRED)
include(Catch)

add_library(tec_test_main OBJECT support/catch_main.cpp)
target_link_libraries(tec_test_main PUBLIC Catch2::Catch2)
# The main must see the tests' standard: Catch2 defines StringMaker<std::string_view> only
# from C++17, and clang 14 defaults to C++14 (GCC 12 to C++17), so a clang-built main lacked
# the string_view printer the tests' CHECKs use.
target_compile_features(tec_test_main PUBLIC cxx_std_20)

add_library(tec_test_flags INTERFACE)
target_link_libraries(tec_test_flags INTERFACE tec::tec tec_dev_flags Catch2::Catch2)
target_compile_options(tec_test_flags INTERFACE -Werror)
target_include_directories(tec_test_flags INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})

# Modules whose tests need more than tec::tec declare it in tests/<module>/deps.cmake,
# which sets TEC_TEST_EXTRA_LIBS (and may set TEC_TEST_SKIP to skip the module).
file(GLOB tec_test_modules LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}
     ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(module IN LISTS tec_test_modules)
  if(NOT IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${module} OR module MATCHES "^(support|install|fuzz)$")
    continue()
  endif()
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*.cpp)
  if(NOT sources)
    continue()
  endif()
  set(TEC_TEST_EXTRA_LIBS "")
  set(TEC_TEST_SKIP OFF)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/deps.cmake)
    include(${CMAKE_CURRENT_SOURCE_DIR}/${module}/deps.cmake)
  endif()
  if(TEC_TEST_SKIP)
    continue()
  endif()
  foreach(source IN LISTS sources)
    # ctest splits a test name at ';': such a Catch case would become two names that match
    # nothing and "pass" without running. Refuse them at configure time.
    file(STRINGS ${source} bad_names REGEX "TEST_CASE\\(\"[^\"]*;")
    if(bad_names)
      message(FATAL_ERROR "${source}: a TEST_CASE name contains ';' (ctest would silently skip it): ${bad_names}")
    endif()
    get_filename_component(name ${source} NAME_WE)
    set(target test_${module}_${name})
    add_executable(${target} ${source} $<TARGET_OBJECTS:tec_test_main>)
    target_link_libraries(${target} PRIVATE tec_test_flags ${TEC_TEST_EXTRA_LIBS})
    catch_discover_tests(${target} TEST_PREFIX "${module}/${name}: "
                         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  endforeach()
endforeach()

# The F/T sensor's two-thread test once more under clang's ThreadSanitizer (when found).
include(${CMAKE_CURRENT_SOURCE_DIR}/hw/tsan.cmake)

# Every public header compiles alone in its own translation unit.
file(GLOB_RECURSE tec_public_headers CONFIGURE_DEPENDS RELATIVE ${PROJECT_SOURCE_DIR}/include
     ${PROJECT_SOURCE_DIR}/include/tec/*.hpp)
set(header_units "")
foreach(header IN LISTS tec_public_headers)
  if(header MATCHES "/detail/" OR header MATCHES "^tec/sim/" OR header STREQUAL "tec/robot/urdf.hpp")
    continue()   # detail/ is private; sim/ needs MuJoCo, urdf.hpp urdfdom: checked below
  endif()
  string(MAKE_C_IDENTIFIER ${header} unit)
  set(unit_file ${CMAKE_CURRENT_BINARY_DIR}/header_units/${unit}.cpp)
  file(CONFIGURE OUTPUT ${unit_file} CONTENT "#include <${header}>\n#include <${header}>\n")
  list(APPEND header_units ${unit_file})
endforeach()
add_library(tec_header_check OBJECT ${header_units})
target_link_libraries(tec_header_check PRIVATE tec::tec tec_dev_flags)
target_compile_options(tec_header_check PRIVATE -Werror)

# The optional URDF header compiles alone too (needs urdfdom).
if(TEC_HAVE_URDF)
  set(unit_file ${CMAKE_CURRENT_BINARY_DIR}/header_units/tec_robot_urdf_hpp.cpp)
  file(CONFIGURE OUTPUT ${unit_file} CONTENT "#include <tec/robot/urdf.hpp>\n#include <tec/robot/urdf.hpp>\n")
  add_library(tec_urdf_header_check OBJECT ${unit_file})
  target_link_libraries(tec_urdf_header_check PRIVATE tec::urdf tec_dev_flags)
  target_compile_options(tec_urdf_header_check PRIVATE -Werror)
endif()

add_subdirectory(install)

# No file of the project points readers to the developers' private notes folder.
add_test(NAME "repo: no file names the private notes folder"
         COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/repo/no_private_paths.cmake)

# docs/closed-loop.md's option table lists every CleaningOptions field, with its plain defaults.
add_test(NAME "docs: CleaningOptions option table"
         COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/docs/option_table.cmake)

# Every C++ snippet of README.md and docs/ compiles (syntax-only, double and float). On by
# default; scripts/test checks them in the GCC build only (the clang build is the tests').
option(TEC_TEST_SNIPPETS "Compile every C++ snippet of README.md and docs/ as a test" ON)
if(TEC_TEST_SNIPPETS)
  include(${CMAKE_CURRENT_SOURCE_DIR}/docs/snippets.cmake)
endif()
