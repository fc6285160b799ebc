# The libfranka adapter and the tactile loop on a real Panda. Built only when libfranka is
# found (it is not in Debian): cmake -DFranka_DIR=/path/to/libfranka/build ...
find_package(Franka 0.9 QUIET)
if(NOT Franka_FOUND)
  message(STATUS "examples/franka skipped: libfranka not found (set Franka_DIR)")
  return()
endif()
message(STATUS "examples/franka: libfranka ${Franka_VERSION}")
add_executable(tactile_panda tactile_panda.cpp)
target_link_libraries(tactile_panda PRIVATE tec::tec Franka::Franka tec_dev_flags)
target_include_directories(tactile_panda PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
