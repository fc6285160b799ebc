# One idea per example: examples/<name>.cpp -> executable tec_example_<name>, or a folder
# with its own CMakeLists.txt (e.g. franka/, built only when its dependency is found).
# The command-line tools (tec-*.cpp, examples/sim/tec-clean) parse their options with CLI11
# and write summary.json with nlohmann-json (Debian: libcli11-dev, nlohmann-json3-dev; both
# header-only, used by the tools only, never by the library). tool_cli.hpp, docs/cli.md.
find_package(CLI11 QUIET CONFIG)
find_package(nlohmann_json QUIET CONFIG)
if(TARGET CLI11::CLI11 AND TARGET nlohmann_json::nlohmann_json)
  add_library(tec_tool_deps INTERFACE)
  target_link_libraries(tec_tool_deps INTERFACE CLI11::CLI11 nlohmann_json::nlohmann_json)
else()
  message(STATUS "tec: the command-line tools (tec-explore, tec-demo, tec-clean) skipped: "
                 "CLI11 or nlohmann_json not found (Debian: libcli11-dev nlohmann-json3-dev)")
endif()
file(GLOB example_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(source IN LISTS example_sources)
  get_filename_component(name ${source} NAME_WE)
  if(name MATCHES "^tec-" AND NOT TARGET tec_tool_deps)
    continue()
  endif()
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE tec::tec tec_dev_flags)
  if(name MATCHES "^tec-")
    target_link_libraries(${name} PRIVATE tec_tool_deps)
  endif()
endforeach()
# tec_tool_test(TOOL EXE NAME CODE c EXPECT "re|re" [FILES ...] [LINES ...] [ABSENT ...]
#               [FILE_EXPECT "file=re|..."] [INTERRUPT "INT=re"] [WORKDIR dir] [CLEAN dir] ARGS ...):
# one ctest case "TOOL: NAME" run by tests/cli/run_cli.cmake (used here and in sim/).
set(tec_cli_dir ${PROJECT_SOURCE_DIR}/tests/cli)
function(tec_tool_test tool exe name)
  cmake_parse_arguments(T "" "CODE;EXPECT;FILES;LINES;CLEAN;ABSENT;FILE_EXPECT;INTERRUPT;WORKDIR" "ARGS" ${ARGN})
  string(JOIN "|" args ${T_ARGS})
  add_test(NAME "${tool}: ${name}"
           COMMAND ${CMAKE_COMMAND} "-DEXE=${exe}" "-DARGS=${args}" "-DCODE=${T_CODE}"
                   "-DEXPECT=${T_EXPECT}" "-DFILES=${T_FILES}" "-DLINES=${T_LINES}" "-DCLEAN=${T_CLEAN}"
                   "-DABSENT=${T_ABSENT}" "-DFILE_EXPECT=${T_FILE_EXPECT}" "-DINTERRUPT=${T_INTERRUPT}"
                   "-DWORKDIR=${T_WORKDIR}" -P ${PROJECT_SOURCE_DIR}/tests/cli/run_cli.cmake)
endfunction()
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

# The tools' command-line contract (docs/cli.md, "Command-line tools"), run on a small cloud
# (tests/cli/cylinder_patch.ply, 1600 points in mm): bad options and files exit with 2 and a
# message naming the option or the file, before any heavy work and without leaving an output
# folder; runs write what --help promises and summary.json; SIGINT/SIGTERM sent by the test
# (tests/cli/interrupt.sh) end a run with 130/143 and every output written.
# tests/cli/run_cli.cmake checks the exit code, the output's regexes, the files and their
# line counts ('|'-separated lists).
if(TEC_BUILD_TESTS AND TARGET tec-explore)
  set(tec_cli_cloud ${tec_cli_dir}/cylinder_patch.ply)
  set(tec_cli_work ${CMAKE_CURRENT_BINARY_DIR}/tec-explore-tests)
  file(MAKE_DIRECTORY ${tec_cli_work})
  # Inputs made here: a cloud with one NaN point, a config file with a bad and one with good
  # values, and a folder given as the cloud.
  file(READ ${tec_cli_cloud} tec_cli_text)
  string(REPLACE "\n-27.720 0.625 -11.162 128 128 128\n" "\nnan 0.625 -11.162 128 128 128\n" tec_cli_text "${tec_cli_text}")
  file(WRITE ${tec_cli_work}/nan_point.ply "${tec_cli_text}")
  file(WRITE ${tec_cli_work}/bad.toml "steps = 3e9\n")
  file(WRITE ${tec_cli_work}/bad_flag.toml "disk = maybe\n")
  file(WRITE ${tec_cli_work}/good.toml "voxel = 0.003\nnk = 20\nsteps = 30\nlaplacian = \"compat\"\n")
  function(tec_explore_test name)
    tec_tool_test(tec-explore $<TARGET_FILE:tec-explore> "${name}" ${ARGN})
  endfunction()
  # Every rejection: exit 2, nothing made (the output folder 'bad' must not appear).
  function(tec_explore_rejects name expect)
    tec_explore_test("${name}" CODE 2 EXPECT "${expect}" ABSENT ${tec_cli_work}/bad ARGS ${ARGN})
  endfunction()
  set(in --in ${tec_cli_cloud} --scale 0.001 --out ${tec_cli_work}/bad)
  tec_explore_test("--help documents trajectory.csv" CODE 0
                   EXPECT "trajectory.csv +one row per agent per tick: tick,agent,x,y,z,nx,ny,nz|--steps N=500|Exit codes: 0 success"
                   ARGS --help)
  tec_explore_test("--version" CODE 0 EXPECT "^tec-explore [0-9]+\\.[0-9]+\\.[0-9]+" ARGS --version)
  tec_explore_rejects("--steps 3e9 is not an integer" "--steps expects a whole number in .1, 10000000., got '3e9'"
                      ${in} --steps 3e9)
  tec_explore_rejects("--steps beyond the integer range" "--steps expects a whole number.*got '99999999999999999999'"
                      ${in} --steps 99999999999999999999)
  tec_explore_rejects("--alpha abc" "--alpha expects a finite number.*got 'abc'" ${in} --alpha abc)
  tec_explore_rejects("--alpha inf" "--alpha expects a finite number in .0, 1e.06., got 'inf'" ${in} --alpha inf)
  tec_explore_rejects("--radius nan" "--radius expects a finite number.*got 'nan'" ${in} --radius nan)
  tec_explore_rejects("--vmax below its range" "--vmax = -0.001 is outside .0, 10." ${in} --vmax -0.001)
  tec_explore_rejects("--nk 1" "--nk = 1 is outside .2, 100000." ${in} --nk 1)
  tec_explore_rejects("--nn 5000" "--nn = 5000 is outside .3, 64." ${in} --nn 5000)
  tec_explore_rejects("--nj 3 below --nn" "--nj 3 must be at least --nn 20" ${in} --nj 3)
  tec_explore_rejects("--seeds with a bad entry" "--seeds .each seed. expects a whole number.*got 'x'" ${in} --seeds 1,x)
  tec_explore_rejects("--laplacian mode" "--laplacian expects accurate or compat, got 'fast'" ${in} --laplacian fast)
  tec_explore_rejects("--sharpness with --disk" "does not apply with --disk" ${in} --disk --sharpness 2)
  tec_explore_rejects("an unknown option" "tec-explore: The following argument was not expected: --bogus" ${in} --bogus)
  tec_explore_rejects("an option without its value" "--steps: 1 required N missing" ${in} --steps)
  tec_explore_rejects("--in missing" "--in '.*no_such.ply': no such file"
                      --in ${tec_cli_work}/no_such.ply --out ${tec_cli_work}/bad)
  tec_explore_rejects("--in a folder" "--in '.*tec-explore-tests' is a folder, not a PLY file"
                      --in ${tec_cli_work} --out ${tec_cli_work}/bad)
  tec_explore_rejects("--out not creatable" "--out: cannot create the output folder '.*cylinder_patch.ply/out'"
                      --in ${tec_cli_cloud} --scale 0.001 --out ${tec_cli_cloud}/out)
  tec_explore_rejects("--target mask unreadable" "--target mask:.*no_such.pgm: cannot read the mask: .*no_such.pgm"
                      ${in} --target mask:${tec_cli_work}/no_such.pgm)
  tec_explore_rejects("--config with a bad value" "--steps expects a whole number in .1, 10000000., got '3e9'"
                      ${in} --config ${tec_cli_work}/bad.toml)
  # (found by tests/fuzz/cli_fuzz.cpp: CLI11's flag conversion threw std::invalid_argument, exit 3)
  tec_explore_rejects("--config with a bad flag value" "--disk expects no value, or true, false, .*, got 'maybe'"
                      ${in} --config ${tec_cli_work}/bad_flag.toml)
  tec_explore_rejects("a flag given a bad value" "--quiet expects no value, or true, .*, got 'x1'" ${in} --quiet=x1)
  tec_explore_rejects("--config missing" "no_such.toml was not readable" ${in} --config ${tec_cli_work}/no_such.toml)
  tec_explore_rejects("start index out of range"
                      "--start-index 100000 is out of range: '.*cylinder_patch.ply' has [0-9]+ points after --voxel"
                      ${in} --voxel 0.003 --nk 20 --start-index 100000)
  tec_explore_rejects("start not finite" "--start .y. expects a finite number.*got 'inf'" ${in} --start 0,inf,0)
  tec_explore_rejects("cloud with no target"
                      "cylinder_patch.ply' has no target: --target hue:200:260 selects none of its 1600 points"
                      ${in} --target hue:200:260)
  tec_explore_rejects("target smaller than one footprint"
                      "target of '.*cylinder_patch.ply' .--target red. has [0-9]+ points, fewer than one footprint holds: pi r_a.2 / h.2 = "
                      ${in} --voxel 0.003 --radius 0.015)
  tec_explore_rejects("fine spacing without --voxel is warned about"
                      "h = 1.2[0-9]+ mm is much finer than the ~3 mm.*--voxel 0.003|fewer than one footprint"
                      ${in} --radius 0.02)
  tec_explore_test("a cloud with a NaN point is reported" CODE 0
                   EXPECT "warning: '.*nan_point.ply': 1 of 1600 points dropped for a non-finite coordinate .NaN or inf.; 1599 points are used"
                   FILE_EXPECT "${tec_cli_work}/nan/summary.json=\"dropped_non_finite\": 1"
                   CLEAN ${tec_cli_work}/nan
                   ARGS --in ${tec_cli_work}/nan_point.ply --scale 0.001 --out ${tec_cli_work}/nan --voxel 0.003 --nk 20 --steps 5)
  # The same patch left in millimetres (no --scale): the library's unit check says what to do.
  tec_explore_test("a cloud in millimetres is named" CODE 0
                   EXPECT "warning: '.*cylinder_patch.ply': the footprint radius 0.0075 is below the point spacing h = 1.2[0-9]*: a footprint covers about one point.*if the cloud is in millimetres, scale it by 0.001"
                   FILE_EXPECT "${tec_cli_work}/mm/summary.json=in millimetres, scale it by 0.001"
                   CLEAN ${tec_cli_work}/mm
                   ARGS --in ${tec_cli_cloud} --out ${tec_cli_work}/mm --nk 10 --steps 5)
  tec_explore_rejects("--oracle-tour with several agents" "--oracle-tour steers one agent: --agents must be 1, not 2"
                      ${in} --oracle-tour 5 --agents 2)
  tec_explore_rejects("--oracle-replan without --oracle-tour" "--oracle-replan applies with --oracle-tour only" ${in} --oracle-replan 5)
  tec_explore_rejects("--oracle-executor without --oracle-tour" "--oracle-executor applies with --oracle-tour only" ${in} --oracle-executor path)
  tec_explore_rejects("--oracle-tour with --no-oracle-tour" "--oracle-tour and --no-oracle-tour exclude each other"
                      ${in} --oracle-tour 5 --no-oracle-tour)
  # Auto: the tour turns itself on where the target is narrower than the disk (the plate's
  # strokes at r_a = 15 mm: a disk at a target point holds a median 41 % target).
  tec_explore_test("the oracle tour on by itself where the target is narrower than the disk" CODE 0
                   EXPECT "oracle tour on .auto.: a disk of r_a centred on a target point holds a median [0-9]+ % target|oracle tour from tick 16 .path executor.: [0-9]+ re-plan"
                   CLEAN ${tec_cli_work}/tour_auto
                   ARGS --in ${PROJECT_SOURCE_DIR}/data/scans/plate.ply --radius 0.015 --out ${tec_cli_work}/tour_auto --nk 20 --steps 40)
  tec_explore_test("the receding oracle tour" CODE 0
                   EXPECT "oracle tour from tick 20 .greedy executor.: [0-9]+ re-plan.s., [0-9.]+ s in all|epsilon as the protocol scores it"
                   CLEAN ${tec_cli_work}/tour
                   ARGS --in ${tec_cli_cloud} --scale 0.001 --out ${tec_cli_work}/tour --voxel 0.003 --nk 20 --steps 60
                        --oracle-tour 20 --oracle-replan 20)
  tec_explore_test("the receding oracle tour, optimised path" CODE 0
                   EXPECT "oracle tour from tick 20 .path executor.: [0-9]+ re-plan.s., [0-9.]+ s in all|epsilon as the protocol scores it"
                   CLEAN ${tec_cli_work}/tour_path
                   ARGS --in ${tec_cli_cloud} --scale 0.001 --out ${tec_cli_work}/tour_path --voxel 0.003 --nk 20 --steps 60
                        --oracle-tour 20 --oracle-replan 20 --oracle-executor path)
  tec_explore_test("a study of two starts" CODE 0
                   EXPECT "voxel grid 3 mm: 1600 -> [0-9]+ points|target .red.: [0-9]+ points|compat Laplacian|run seed 1: start index [0-9]+|run seed 2: start index [0-9]+|summary over 2 runs|tick +100: epsilon"
                   FILES "${tec_cli_work}/study/runs.csv|${tec_cli_work}/study/seed_1/trajectory.csv|${tec_cli_work}/study/seed_2/epsilon.csv"
                   LINES "${tec_cli_work}/study/summary.csv=3|${tec_cli_work}/study/runs.csv=5|${tec_cli_work}/study/seed_2/trajectory.csv=121"
                   FILE_EXPECT "${tec_cli_work}/study/summary.json=\"status\": \"completed\"|${tec_cli_work}/study/summary.json=\"name\": \"epsilon mean at tick 100\""
                   CLEAN ${tec_cli_work}/study
                   ARGS --in ${tec_cli_cloud} --scale 0.001 --out ${tec_cli_work}/study --voxel 0.003 --nk 20 --steps 120
                        --starts 2 --laplacian compat --unit-gradient --no-transport --disk --vmax 0.002 --amax 0.004)
  tec_explore_test("a start given by coordinates" CODE 0
                   EXPECT "--start .0, 0.02, 0. m: nearest cloud point [0-9]+ at|run seed 5: start index [0-9]+ [0-9]+"
                   LINES "${tec_cli_work}/start/trajectory.csv=41" CLEAN ${tec_cli_work}/start
                   ARGS --in ${tec_cli_cloud} --scale 0.001 --out ${tec_cli_work}/start --voxel 0.003 --nk 20 --steps 20
                        --start 0,20,0 --seed 5 --agents 2 --sharpness 2)
  # Options from --config, the output folder relative to the working folder and a quote in
  # its name: gnuplot (no shell) still draws the picture; summary.json records the options.
  tec_explore_test("--config, a relative --out with a quote" CODE 0
                   EXPECT "wrote it's out/exploration.png|wrote it's out/summary.json .completed."
                   LINES "${tec_cli_work}/it's out/trajectory.csv=31"
                   FILE_EXPECT "${tec_cli_work}/it's out/summary.json=\"steps\": {[^}]*\"given\": true[^}]*\"value\": \"30\""
                   CLEAN "${tec_cli_work}/it's out" WORKDIR ${tec_cli_work}
                   ARGS --in ${tec_cli_cloud} --scale 0.001 --out "it's out" --config ${tec_cli_work}/good.toml)
  tec_explore_test("SIGINT during a run" CODE 130 INTERRUPT "INT=exploring +[1-9]0 %"
                   EXPECT "exploring: interrupted .SIGINT. at [0-9]+/200000 ticks|tec-explore: interrupted by SIGINT"
                   FILES "${tec_cli_work}/sigint/trajectory.ply|${tec_cli_work}/sigint/heat.ply"
                   FILE_EXPECT "${tec_cli_work}/sigint/summary.json=\"status\": \"interrupted\"|${tec_cli_work}/sigint/summary.json=\"signal\": \"SIGINT\"|${tec_cli_work}/sigint/summary.json=\"exit_code\": 130"
                   CLEAN ${tec_cli_work}/sigint
                   ARGS --in ${tec_cli_cloud} --scale 0.001 --out ${tec_cli_work}/sigint --voxel 0.003 --nk 20 --steps 200000)
  tec_explore_test("SIGTERM during a study" CODE 143 INTERRUPT "TERM=seed 2 +[1-9]0 %"
                   EXPECT "seed 2: interrupted .SIGTERM.|summary over 1 runs"
                   FILES "${tec_cli_work}/sigterm/seed_2/trajectory.csv"
                   LINES "${tec_cli_work}/sigterm/runs.csv=6"
                   FILE_EXPECT "${tec_cli_work}/sigterm/summary.json=\"status\": \"interrupted\"|${tec_cli_work}/sigterm/summary.json=\"exit_code\": 143"
                   CLEAN ${tec_cli_work}/sigterm
                   ARGS --in ${tec_cli_cloud} --scale 0.001 --out ${tec_cli_work}/sigterm --voxel 0.003 --nk 20 --steps 50000
                        --seeds 1,2,3)
endif()
if(TEC_BUILD_TESTS AND TARGET tec-demo)
  set(tec_demo_work ${CMAKE_CURRENT_BINARY_DIR}/tec-demo-tests)
  tec_tool_test(tec-demo $<TARGET_FILE:tec-demo> "--data missing" CODE 2
                EXPECT "tec-demo: --data '.*no_such': the data folder does not exist" ABSENT ${tec_demo_work}/bad
                ARGS --data ${tec_demo_work}/no_such --out ${tec_demo_work}/bad)
  tec_tool_test(tec-demo $<TARGET_FILE:tec-demo> "--points 0" CODE 2 EXPECT "--points = 0 is outside .1, 2000000."
                ABSENT ${tec_demo_work}/bad ARGS --data ${PROJECT_SOURCE_DIR}/data --out ${tec_demo_work}/bad --points 0)
  tec_tool_test(tec-demo $<TARGET_FILE:tec-demo> "--seed -1" CODE 2 EXPECT "--seed expects a whole number in .0, [0-9]+., got '-1'"
                ABSENT ${tec_demo_work}/bad ARGS --data ${PROJECT_SOURCE_DIR}/data --out ${tec_demo_work}/bad --seed -1)
  tec_tool_test(tec-demo $<TARGET_FILE:tec-demo> "--out required" CODE 2 EXPECT "--out DIR is required"
                ARGS --data ${PROJECT_SOURCE_DIR}/data)
  # The two runs' view.html load and draw in headless chromium with no console error
  # (tests/io/view_browser.py; skipped, exit 77, where chromium is not installed).
  set_tests_properties("tec-explore: a study of two starts" "tec-explore: a start given by coordinates"
                       PROPERTIES FIXTURES_SETUP tec_explore_runs)
  add_test(NAME "tec-explore: view.html loads in chromium"
           COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/io/view_browser.py --load
                   ${tec_cli_work}/study/seed_1/view.html ${tec_cli_work}/study/seed_2/view.html
                   ${tec_cli_work}/start/view.html)
  set_tests_properties("tec-explore: view.html loads in chromium"
                       PROPERTIES FIXTURES_REQUIRED tec_explore_runs SKIP_RETURN_CODE 77 TIMEOUT 300)
endif()
