find_package(GTest REQUIRED)
include(GoogleTest)

# One executable per area; each links the library. Test data lives in tests/data.
# brachio_test(NAME SOURCES... [SERIAL]): SERIAL runs its tests one at a time, alone (RUN_SERIAL).
function(brachio_test name)
  set(_serial FALSE)
  set(_sources ${ARGN})
  if("SERIAL" IN_LIST _sources)
    set(_serial TRUE)
    list(REMOVE_ITEM _sources SERIAL)
  endif()
  add_executable(${name} ${_sources})
  target_link_libraries(${name} PRIVATE brachio::core GTest::gtest_main)
  target_compile_options(${name} PRIVATE ${BRACHIO_WARNINGS})
  # Tests reach the library's internal headers (src/<layer>/*_internal.h) too.
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_compile_definitions(${name} PRIVATE ${BRACHIO_DEFINITIONS}
    BRACHIO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    BRACHIO_CLI="$<TARGET_FILE:brachio>")
  # Named after their file (viz_test.Suite.Test), so that `ctest -R viz` selects a file's tests.
  gtest_discover_tests(${name} TEST_PREFIX "${name}." DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 RUN_SERIAL ${_serial})
endfunction()

brachio_test(dynamics_test dynamics_test.cc)
brachio_test(control_test control_test.cc)
brachio_test(simulator_test simulator_test.cc)
brachio_test(integrator_test integrator_test.cc)
brachio_test(model_io_test model_io_test.cc)
brachio_test(cli_test cli_test.cc)
add_dependencies(cli_test brachio)
# The bad-input corpus: every command and file type, one row per case.
brachio_test(bad_input_test bad_input_test.cc)
add_dependencies(bad_input_test brachio brachio-emulator)
target_compile_definitions(bad_input_test PRIVATE BRACHIO_EMULATOR="$<TARGET_FILE:brachio-emulator>")
brachio_test(ladder_design_test ladder_design_test.cc)
# Model interchange: URDF import (AcroMonk), export -> import round trips, the MuJoCo cross-check;
# `model import|export` and `crosscheck` end to end.
brachio_test(interop_test interop_test.cc)
brachio_test(interop_cli_test interop_cli_test.cc)
brachio_test(urdf_import_stages_test urdf_import_stages_test.cc)
add_dependencies(interop_cli_test brachio)
brachio_test(config_test config_test.cc)
# One field description per format: a new format's reader, writer, checks, JSON and reference
# from it; `brachio formats` is docs/formats.md.
brachio_test(formats_test formats_test.cc)
add_dependencies(formats_test brachio)
# Outputs never destroy: files replaced whole, links written through, devices and FIFOs written directly.
brachio_test(output_policy_test output_policy_test.cc)
add_dependencies(output_policy_test brachio)
# Records that never mix or tear: two writers into one log or study folder, links, FIFOs, `-o -`
# and a full disk, end to end.
brachio_test(records_test records_test.cc)
add_dependencies(records_test brachio brachio-emulator)
target_compile_definitions(records_test PRIVATE BRACHIO_EMULATOR="$<TARGET_FILE:brachio-emulator>")
brachio_test(problem_test problem_test.cc)
brachio_test(uneven_ladder_test uneven_ladder_test.cc)
# Enum names: every enum's table against the spellings files, logs and messages use.
brachio_test(enum_names_test enum_names_test.cc)
brachio_test(stop_signals_test stop_signals_test.cc)
brachio_test(design_cli_test design_cli_test.cc)
add_dependencies(design_cli_test brachio)
# `brachio study` on MPI ranks and threads, killed and resumed, a changed study refused.
brachio_test(study_cli_test study_cli_test.cc)
add_dependencies(study_cli_test brachio)
brachio_test(study_runner_test study_runner_test.cc)
# Bounded work and safe stops: items in bounded memory and index order, stop flags, verify, map
# and study stopped by signals and resumed, `verify --samples 10000000` under 100 MB.
brachio_test(bounded_work_test bounded_work_test.cc)
add_dependencies(bounded_work_test brachio)

# The malloc guard replaces the global allocator, so it gets a process of its own.
brachio_test(no_allocation_test no_allocation_test.cc malloc_guard.cc)

# Swing-up design layer: library tests and the design/map swingup CLI end to end.
brachio_test(swingup_test swingup_test.cc)
brachio_test(swingup_cli_test swingup_cli_test.cc)
add_dependencies(swingup_cli_test brachio)

# Runtime controller: supervisor, estimator, simulated robot and run loop; `brachio run` end to
# end; Supervisor::Step under the malloc guard (its own process: the guard replaces malloc).
brachio_test(runtime_test runtime_test.cc)
brachio_test(realtime_test realtime_test.cc)
brachio_test(runtime_cli_test runtime_cli_test.cc)
add_dependencies(runtime_cli_test brachio)
brachio_test(runtime_no_allocation_test runtime_no_allocation_test.cc malloc_guard.cc)
# The runtime on the config's bars as points: an irregular ladder flown, the simulated robot on
# bars at different heights, plants that cannot reach the bars refused by run, verify, emulator.
brachio_test(uneven_runtime_test uneven_runtime_test.cc)
add_dependencies(uneven_runtime_test brachio brachio-emulator)
target_compile_definitions(uneven_runtime_test PRIVATE BRACHIO_EMULATOR="$<TARGET_FILE:brachio-emulator>")
brachio_test(two_arms_test two_arms_test.cc)

# UDP hardware link: the wire protocol (CRC32, layout, round trips, rejection); UdpRobot in
# process; brachio-emulator + `brachio run --robot udp://` end to end over loopback.
brachio_test(protocol_test protocol_test.cc)
brachio_test(udp_test udp_test.cc)
add_dependencies(udp_test brachio brachio-emulator)
target_compile_definitions(udp_test PRIVATE BRACHIO_EMULATOR="$<TARGET_FILE:brachio-emulator>")
# The same in real time with faults: both processes paced on the wall clock, so one at a time.
brachio_test(stop_signals_cli_test stop_signals_cli_test.cc)
brachio_test(no_nan_output_test no_nan_output_test.cc)
add_dependencies(no_nan_output_test brachio)
add_dependencies(stop_signals_cli_test brachio brachio-emulator)
target_compile_definitions(stop_signals_cli_test PRIVATE BRACHIO_EMULATOR="$<TARGET_FILE:brachio-emulator>")

brachio_test(realtime_hil_test realtime_hil_test.cc SERIAL)
add_dependencies(realtime_hil_test brachio brachio-emulator)
target_compile_definitions(realtime_hil_test PRIVATE BRACHIO_EMULATOR="$<TARGET_FILE:brachio-emulator>")

# Pictures of the robot: stick-figure geometry, resampling, reading simulate trajectories and run
# logs into scenes, the CSV text reader; `brachio animate` end to end (GIF frames and delays,
# SVG/PNG, bad input).
brachio_test(viz_test viz_test.cc)
brachio_test(animate_cli_test animate_cli_test.cc)
add_dependencies(animate_cli_test brachio)

# The notebooks (a fixture: every notebook, then brachio-report, into report-ci/), then a check
# that the report's numbers are the library's. The full report takes seconds, so the suite
# builds the full one; `--fast` (fewer seeds, smaller grids) is there for slower machines.
if(BRACHIO_BUILD_NOTEBOOKS)
  string(REPLACE ";" "," _notebook_names "${BRACHIO_NOTEBOOK_NAMES}")
  add_test(NAME notebooks
           COMMAND ${CMAKE_COMMAND} -DBIN=${BRACHIO_NOTEBOOK_BIN_DIR} -DSRC=${PROJECT_SOURCE_DIR}/notebooks-cpp
                   -DNAMES=${_notebook_names} -DOUT=${PROJECT_BINARY_DIR}/report-ci -DFAST=OFF
                   -P ${PROJECT_SOURCE_DIR}/notebooks-cpp/run_notebooks.cmake)
  set_tests_properties(notebooks PROPERTIES FIXTURES_SETUP report TIMEOUT 600)
  add_executable(report_test report_test.cc)
  target_link_libraries(report_test PRIVATE brachio::core GTest::gtest_main nlohmann_json::nlohmann_json)
  target_compile_options(report_test PRIVATE ${BRACHIO_WARNINGS})
  target_compile_definitions(report_test PRIVATE ${BRACHIO_DEFINITIONS}
    BRACHIO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    BRACHIO_REPORT_DIR="${PROJECT_BINARY_DIR}/report-ci"
    BRACHIO_REPORT_TOOL="$<TARGET_FILE:brachio-report>")
  add_dependencies(report_test brachio-report)
  gtest_discover_tests(report_test TEST_PREFIX "report_test." DISCOVERY_TIMEOUT 60
                       PROPERTIES TIMEOUT 300 FIXTURES_REQUIRED report)
endif()

# brachio as a package: tests/consumer, a project of its own, finds brachio (installed into a
# prefix inside the build tree; the build tree itself), designs the 0.6 m ladder for table1
# through the public API and checks ω. Same generator, compiler and build type; brachio itself is
# not rebuilt.
foreach(_mode IN ITEMS install build-tree)
  if(_mode STREQUAL "install")
    set(_name package.ConsumerFindsBrachio)
  else()
    set(_name package.ConsumerFindsBrachioBuildTree)
  endif()
  add_test(NAME ${_name}
           COMMAND ${CMAKE_COMMAND} -DMODE=${_mode} -DBUILD=${PROJECT_BINARY_DIR} -DCONFIG=$<CONFIG>
                   -DPREFIX=${CMAKE_CURRENT_BINARY_DIR}/package/prefix
                   -DSRC=${CMAKE_CURRENT_SOURCE_DIR}/consumer
                   -DWORK=${CMAKE_CURRENT_BINARY_DIR}/package/consumer-${_mode}
                   -DGENERATOR=${CMAKE_GENERATOR} -DMAKE_PROGRAM=${CMAKE_MAKE_PROGRAM}
                   -DCXX=${CMAKE_CXX_COMPILER}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/package_test.cmake)
  set_tests_properties(${_name} PROPERTIES TIMEOUT 300)
endforeach()

# Robust design: uncertainty files, sampling, verification through the runtime, the robust
# ladder design, and `brachio verify` end to end.
brachio_test(robust_test robust_test.cc)
add_dependencies(robust_test brachio)
# Ladder uncertainty: bar displacements read, drawn and flown by verify.
brachio_test(ladder_uncertainty_test ladder_uncertainty_test.cc)

# Motion logs for identification: run logs, trajectories, column maps, windows, bad input.
brachio_test(motion_log_test motion_log_test.cc)
# Identification on synthetic logs with a known answer, and brachio identify end to end.
brachio_test(identify_test identify_test.cc)
brachio_test(identify_terms_test identify_terms_test.cc)
add_dependencies(identify_test brachio)
brachio_test(identify_cli_test identify_cli_test.cc)
add_dependencies(identify_cli_test brachio)

# The drive's lag and torque–speed line, the sensor offsets, in the plant and the runtime.
brachio_test(drive_terms_test drive_terms_test.cc malloc_guard.cc)
# The drive's terms and the centre-of-mass offsets in the export, the cross-check and the import.
brachio_test(drive_interop_test drive_interop_test.cc)
add_dependencies(drive_interop_test brachio)
# The optional model terms recovered from `brachio run` logs, and the identify-and-redesign loop.
brachio_test(identify_runtime_terms_test identify_runtime_terms_test.cc)
add_dependencies(identify_runtime_terms_test brachio)
