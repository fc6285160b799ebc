# Runs a command-line tool and checks what it did (used by the tool tests that
# examples/CMakeLists.txt and examples/sim/CMakeLists.txt register):
#   cmake -DEXE=... -DARGS="a|b|c" -DCODE=2 -DEXPECT="regex1|regex2" [-DFILES="f1|f2"]
#         [-DLINES="file=count|file=count"] [-DABSENT="p1|p2"] [-DFILE_EXPECT="file=regex|..."]
#         [-DINTERRUPT="INT=regex"] [-DCLEAN=dir] [-DWORKDIR=dir] -P run_cli.cmake
# ARGS, EXPECT, FILES, LINES, ABSENT and FILE_EXPECT are '|'-separated (so a regex cannot
# contain '|'). Removes CLEAN first (no stale output can pass). With INTERRUPT the tool runs
# under tests/cli/interrupt.sh, which sends it the signal once its output matches the regex.
# Fails unless the exit code is CODE, the output (stdout and stderr together) matches every
# regex of EXPECT, every file of FILES exists, each file of LINES has that many lines, no path
# of ABSENT exists (e.g. no empty output folder after a rejection) and each file of
# FILE_EXPECT matches its regex.
if(CLEAN)
  file(REMOVE_RECURSE "${CLEAN}")
endif()
if(NOT WORKDIR)
  set(WORKDIR "${CMAKE_CURRENT_BINARY_DIR}")
endif()
file(MAKE_DIRECTORY "${WORKDIR}")
string(REPLACE "|" ";" args "${ARGS}")
if(INTERRUPT)
  string(REGEX REPLACE "=.*" "" signal "${INTERRUPT}")
  string(REGEX REPLACE "^[A-Z]+=" "" when "${INTERRUPT}")
  string(MD5 tag "${ARGS}")
  execute_process(COMMAND sh ${CMAKE_CURRENT_LIST_DIR}/interrupt.sh ${signal} "${when}" 300 "${WORKDIR}/interrupt-${tag}.log"
                          ${EXE} ${args}
                  WORKING_DIRECTORY "${WORKDIR}" RESULT_VARIABLE code OUTPUT_VARIABLE out ERROR_VARIABLE err)
else()
  execute_process(COMMAND ${EXE} ${args} WORKING_DIRECTORY "${WORKDIR}" RESULT_VARIABLE code OUTPUT_VARIABLE out
                  ERROR_VARIABLE err)
endif()
set(all "${out}${err}")
if(NOT code STREQUAL "${CODE}")
  message(FATAL_ERROR "exit code ${code}, expected ${CODE}; output:\n${all}")
endif()
string(REPLACE "|" ";" expect "${EXPECT}")
foreach(re IN LISTS expect)
  if(NOT all MATCHES "${re}")
    message(FATAL_ERROR "the output does not match '${re}'; output:\n${all}")
  endif()
endforeach()
string(REPLACE "|" ";" files "${FILES}")
foreach(f IN LISTS files)
  if(NOT EXISTS "${f}")
    message(FATAL_ERROR "${f} was not written; output:\n${all}")
  endif()
endforeach()
string(REPLACE "|" ";" absent "${ABSENT}")
foreach(f IN LISTS absent)
  if(EXISTS "${f}")
    message(FATAL_ERROR "${f} exists but must not; output:\n${all}")
  endif()
endforeach()
string(REPLACE "|" ";" line_counts "${LINES}")
foreach(entry IN LISTS line_counts)
  string(REGEX REPLACE "=[0-9]+$" "" file "${entry}")
  string(REGEX REPLACE ".*=" "" count "${entry}")
  file(STRINGS "${file}" lines)
  list(LENGTH lines n)
  if(NOT n EQUAL count)
    message(FATAL_ERROR "${file} has ${n} lines, expected ${count}")
  endif()
endforeach()
string(REPLACE "|" ";" file_expect "${FILE_EXPECT}")
foreach(entry IN LISTS file_expect)
  string(REGEX REPLACE "=.*" "" file "${entry}")
  string(REGEX REPLACE "^[^=]*=" "" re "${entry}")
  if(NOT EXISTS "${file}")
    message(FATAL_ERROR "${file} was not written; output:\n${all}")
  endif()
  file(READ "${file}" text)
  if(NOT text MATCHES "${re}")
    message(FATAL_ERROR "${file} does not match '${re}':\n${text}")
  endif()
endforeach()
message(STATUS "exit code ${code} and the output as expected")
