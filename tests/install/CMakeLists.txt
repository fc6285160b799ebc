# Installs tec into a fresh prefix and builds small consumers against find_package(tec):
# tec::tec (header-only, nothing of tec::compiled), tec::urdf and tec::compiled when built;
# checks tec_DATA_DIR and the installed command-line tool.
add_test(NAME "install: consumer builds against the installed package"
  COMMAND ${CMAKE_COMMAND}
    -DTEC_BINARY_DIR=${PROJECT_BINARY_DIR}
    -DCONSUMER_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/work
    -DCXX=${CMAKE_CXX_COMPILER}
    -DEXPECT_URDF=${TEC_HAVE_URDF}
    -DEXPECT_COMPILED=${TEC_BUILD_COMPILED}
    "-DEXPECT_TOOLS=$<TARGET_EXISTS:tec-explore>"
    -P ${CMAKE_CURRENT_SOURCE_DIR}/run_consumer.cmake)
