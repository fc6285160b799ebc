# Script mode: installs tec into a fresh prefix, then imports the installed module (not the
# build tree's) and checks that it finds the installed data and computes a Laplacian.
file(REMOVE_RECURSE ${WORK_DIR})
set(prefix ${WORK_DIR}/prefix)
execute_process(COMMAND ${CMAKE_COMMAND} --install ${TEC_BINARY_DIR} --prefix ${prefix}
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "install failed: ${err}")
endif()
set(check [=[
import os, sys, tec
here = os.path.dirname(tec.__file__)
assert here.startswith(sys.argv[1]), here
data = tec.data_dir()
assert data.startswith(sys.argv[1]) and os.path.isfile(os.path.join(data, "bunny.ply")), data
V, F = tec.read_ply_mesh(os.path.join(data, "bunny.ply"))
L, M = tec.mesh_laplacian(V, F)
assert L.shape == (len(V), len(V))
print("installed tec", tec.__version__, "at", here)
]=])
execute_process(COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${prefix}/${PYTHON_DIR} PYTHONDONTWRITEBYTECODE=1
                        ${PYTHON} -c "${check}" ${prefix}
                WORKING_DIRECTORY ${WORK_DIR}
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the installed module failed (${rc}):\n${out}\n${err}")
endif()
message(STATUS "${out}")
