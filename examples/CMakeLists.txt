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

# tec-explore's command-line contract, run on a small cloud (tests/cli/cylinder_patch.ply,
# 1600 points in mm): bad inputs exit with 2 and a message naming the option or the file; a
# study and a fixed-start run write what --help promises. tests/cli/run_cli.cmake checks the
# exit code, the output's regexes, the files and their line counts ('|'-separated lists).
if(TEC_BUILD_TESTS AND TARGET tec-explore)
  set(tec_cli_dir ${PROJECT_SOURCE_DIR}/tests/cli)
  set(tec_cli_cloud ${tec_cli_dir}/cylinder_patch.ply)
  set(tec_cli_work ${CMAKE_CURRENT_BINARY_DIR}/tec-explore-tests)
  function(tec_explore_test name)
    cmake_parse_arguments(T "" "CODE;EXPECT;FILES;LINES;CLEAN" "ARGS" ${ARGN})
    string(JOIN "|" args ${T_ARGS})
    add_test(NAME "tec-explore: ${name}"
             COMMAND ${CMAKE_COMMAND} "-DEXE=$<TARGET_FILE:tec-explore>" "-DARGS=${args}" "-DCODE=${T_CODE}"
                     "-DEXPECT=${T_EXPECT}" "-DFILES=${T_FILES}" "-DLINES=${T_LINES}" "-DCLEAN=${T_CLEAN}"
                     -P ${tec_cli_dir}/run_cli.cmake)
  endfunction()
  set(in --in ${tec_cli_cloud} --scale 0.001 --out ${tec_cli_work}/bad)
  tec_explore_test("--help documents trajectory.csv" CODE 0
                   EXPECT "trajectory.csv +one row per agent per tick: tick,agent,x,y,z,nx,ny,nz" ARGS --help)
  tec_explore_test("--steps 3e9 is not an integer" CODE 2
                   EXPECT "--steps expects a whole number in .1, 10000000., got '3e9'" ARGS ${in} --steps 3e9)
  tec_explore_test("--steps beyond the integer range" CODE 2
                   EXPECT "--steps expects a whole number.*got '99999999999999999999'" ARGS ${in} --steps 99999999999999999999)
  tec_explore_test("--alpha abc" CODE 2 EXPECT "--alpha expects a finite number.*got 'abc'" ARGS ${in} --alpha abc)
  tec_explore_test("--radius nan" CODE 2 EXPECT "--radius expects a finite number.*got 'nan'" ARGS ${in} --radius nan)
  tec_explore_test("--vmax below its range" CODE 2 EXPECT "--vmax = -0.001 is outside .0, 10." ARGS ${in} --vmax -0.001)
  tec_explore_test("--seeds with a bad entry" CODE 2 EXPECT "--seeds .each seed. expects a whole number.*got 'x'"
                   ARGS ${in} --seeds 1,x)
  tec_explore_test("--laplacian mode" CODE 2 EXPECT "--laplacian expects accurate or compat, got 'fast'"
                   ARGS ${in} --laplacian fast)
  tec_explore_test("--sharpness with --disk" CODE 2 EXPECT "does not apply with --disk" ARGS ${in} --disk --sharpness 2)
  tec_explore_test("start index out of range" CODE 2
                   EXPECT "--start-index 100000 is out of range: '.*cylinder_patch.ply' has [0-9]+ points after --voxel"
                   ARGS ${in} --voxel 0.003 --nk 20 --start-index 100000)
  tec_explore_test("start not finite" CODE 2 EXPECT "--start .y. expects a finite number.*got 'inf'"
                   ARGS ${in} --start 0,inf,0)
  tec_explore_test("cloud with no target" CODE 2
                   EXPECT "cylinder_patch.ply' has no target: --target hue:200:260 selects none of its 1600 points"
                   ARGS ${in} --target hue:200:260)
  tec_explore_test("target smaller than one footprint" CODE 2
                   EXPECT "target of '.*cylinder_patch.ply' .--target red. has [0-9]+ points, fewer than one footprint holds: pi r_a.2 / h.2 = "
                   ARGS ${in} --voxel 0.003 --radius 0.015)
  tec_explore_test("fine spacing without --voxel is warned about" CODE 2
                   EXPECT "h = 1.2[0-9]+ mm is much finer than the ~3 mm.*--voxel 0.003|fewer than one footprint"
                   ARGS ${in} --radius 0.02)
  tec_explore_test("a study of two starts" CODE 0
                   EXPECT "voxel grid 3 mm: 1600 -> [0-9]+ points|target .red.: [0-9]+ points|compat Laplacian|run seed 1: start index [0-9]+|run seed 2: start index [0-9]+|summary over 2 runs|tick +100: epsilon"
                   FILES "${tec_cli_work}/study/runs.csv|${tec_cli_work}/study/seed_1/trajectory.csv|${tec_cli_work}/study/seed_2/epsilon.csv"
                   LINES "${tec_cli_work}/study/summary.csv=3|${tec_cli_work}/study/runs.csv=5|${tec_cli_work}/study/seed_2/trajectory.csv=121"
                   CLEAN ${tec_cli_work}/study
                   ARGS --in ${tec_cli_cloud} --scale 0.001 --out ${tec_cli_work}/study --voxel 0.003 --nk 20 --steps 120
                        --starts 2 --laplacian compat --unit-gradient --no-transport --disk --vmax 0.002 --amax 0.004)
  tec_explore_test("a start given by coordinates" CODE 0
                   EXPECT "--start .0, 0.02, 0. m: nearest cloud point [0-9]+ at|run seed 5: start index [0-9]+ [0-9]+"
                   LINES "${tec_cli_work}/start/trajectory.csv=41" CLEAN ${tec_cli_work}/start
                   ARGS --in ${tec_cli_cloud} --scale 0.001 --out ${tec_cli_work}/start --voxel 0.003 --nk 20 --steps 20
                        --start 0,20,0 --seed 5 --agents 2 --sharpness 2)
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
