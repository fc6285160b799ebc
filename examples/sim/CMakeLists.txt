# The closed loop on MuJoCo (needs tec::sim, i.e. Debian's libmujoco-dev + libqhull-dev).
if(NOT TARGET tec_sim)
  message(STATUS "tec: examples/sim (tec-clean, the simulated cleaning demo) skipped: MuJoCo not found")
  return()
endif()
if(NOT TARGET tec_tool_deps)
  return()  # examples/CMakeLists.txt said why
endif()
add_executable(tec-clean tec-clean.cpp)
target_link_libraries(tec-clean PRIVATE tec::sim tec_dev_flags tec_tool_deps)
target_include_directories(tec-clean PRIVATE ${PROJECT_SOURCE_DIR}/benchmarks ${PROJECT_SOURCE_DIR}/examples)

# tec-clean's command-line contract (docs/cli.md): bad options exit with 2 before MuJoCo
# starts, naming the option and the value, and leave no output folder; SIGINT during the
# exploration holds the arm, writes every output and summary.json marked "interrupted", and
# exits with 130 (tests/cli/run_cli.cmake and interrupt.sh; tec_tool_test is
# examples/CMakeLists.txt's).
if(TEC_BUILD_TESTS)
  set(tec_clean_work ${CMAKE_CURRENT_BINARY_DIR}/tec-clean-tests)
  function(tec_clean_rejects name expect)
    tec_tool_test(tec-clean $<TARGET_FILE:tec-clean> "${name}" CODE 2 EXPECT "${expect}" ABSENT ${tec_clean_work}/bad
                  ARGS --out ${tec_clean_work}/bad ${ARGN})
  endfunction()
  tec_tool_test(tec-clean $<TARGET_FILE:tec-clean> "--help lists defaults, units and exit codes" CODE 0
                EXPECT "--force X=5 +desired contact force along the tool axis .below the 30 N ceiling. .N; .0, 29..|Exit codes: 0 success"
                ARGS --help)
  tec_tool_test(tec-clean $<TARGET_FILE:tec-clean> "--version" CODE 0 EXPECT "^tec-clean [0-9]+\\.[0-9]+" ARGS --version)
  tec_clean_rejects("--force abc" "tec-clean: --force expects a finite number in .0, 29., got 'abc'" --force abc)
  tec_clean_rejects("--time-limit -10" "--time-limit = -10 is outside .0, 3600." --time-limit -10)
  tec_clean_rejects("--time-limit nan" "--time-limit expects a finite number in .0, 3600., got 'nan'" --time-limit nan)
  tec_clean_rejects("--time-limit 1e9" "--time-limit = 1e9 is outside .0, 3600." --time-limit 1e9)
  tec_clean_rejects("--time-limit inf" "--time-limit expects a finite number in .0, 3600., got 'inf'" --time-limit inf)
  tec_clean_rejects("--n-eigen 1" "--n-eigen = 1 is outside .2, 2000." --n-eigen 1)
  tec_clean_rejects("--alpha inf" "--alpha expects a finite number in .0, 1e.06., got 'inf'" --alpha inf)
  tec_clean_rejects("--object mug" "--object expects plate, bowl or cup, got 'mug'" --object mug)
  tec_clean_rejects("--force-pid with two gains" "--force-pid expects KP,KI,KD, got '1,2'" --force-pid 1,2)
  tec_clean_rejects("--rot-gains not a number" "--rot-gains .D. expects a finite number in .0, 10000., got 'x'" --rot-gains 30,x)
  tec_clean_rejects("--view tilt out of range" "--view .TILT. = 100 is outside .0, 90. deg" --view 100,0)
  tec_clean_rejects("--angular-ff with --no-angular-ff" "--angular-ff and --no-angular-ff exclude each other"
                    --angular-ff --no-angular-ff)
  tec_clean_rejects("an unknown option" "The following arguments? w[a-z]+ not expected: .*--speed" --speed 3)
  tec_tool_test(tec-clean $<TARGET_FILE:tec-clean> "--out not creatable" CODE 2
                EXPECT "--out: cannot create the output folder '.*CMakeLists.txt/out'"
                ARGS --out ${PROJECT_SOURCE_DIR}/CMakeLists.txt/out)
  # Ctrl-C once the sponge is on the plate, into a relative output folder (the plots are
  # drawn there: gnuplot runs in the folder, no shell). About 10 s on one core.
  set(run ${tec_clean_work}/run)
  tec_tool_test(tec-clean $<TARGET_FILE:tec-clean> "SIGINT while exploring writes every output" CODE 130
                INTERRUPT "INT=simulating +[0-9]+ %.*. explore,"
                EXPECT "simulating: interrupted .SIGINT., holding and finishing|tec-clean: interrupted by SIGINT at t = [0-9.]+ s: the arm held its pose"
                FILES "${run}/control.csv|${run}/exploration.csv|${run}/events.csv|${run}/measurements.csv|${run}/dirt_after.ply|${run}/model_final_target.ply|${run}/force.png|${run}/path.png"
                FILE_EXPECT "${run}/summary.json=\"status\": \"interrupted\"|${run}/summary.json=\"signal\": \"SIGINT\"|${run}/summary.json=\"name\": \"dirt removed\"|${run}/exploration.csv=\n[0-9.]+,[^\n]*\n[0-9.]+,"
                CLEAN ${run} WORKDIR ${tec_clean_work}
                ARGS --out run --time-limit 30)
endif()
