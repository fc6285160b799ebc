# One idea per example: examples/<name>.cpp -> executable tec_example_<name>, or a folder
# with its own CMakeLists.txt (e.g. franka/, built only when its dependency is found).
file(GLOB example_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(source IN LISTS example_sources)
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE tec::tec tec_dev_flags)
endforeach()
file(GLOB example_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir IN LISTS example_dirs)
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
# The exploration command-line tool is installed with the package.
if(TARGET tec-explore)
  install(TARGETS tec-explore RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
