cmake_minimum_required(VERSION 3.20)
project(brachio VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Gait design workbench for underactuated two-link brachiating robots")

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)

# Built on its own, brachio builds everything and defaults to Release; added to another project
# with add_subdirectory, it builds the library and the commands only and leaves the build type
# to that project. (PROJECT_IS_TOP_LEVEL needs CMake 3.21.)
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(BRACHIO_TOP_LEVEL ON)
else()
  set(BRACHIO_TOP_LEVEL OFF)
endif()
if(BRACHIO_TOP_LEVEL AND NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(BRACHIO_BUILD_TESTS "Build the test suite" ${BRACHIO_TOP_LEVEL})
option(BRACHIO_BUILD_BENCHMARKS "Build the benchmarks" ${BRACHIO_TOP_LEVEL})
option(BRACHIO_BUILD_NOTEBOOKS "Build the notebooks and the report target" ${BRACHIO_TOP_LEVEL})
option(BRACHIO_BUILD_FUZZERS "Build the libFuzzer targets in fuzz/ (Clang; instruments the library: use a build directory of its own, see scripts/fuzz)" OFF)

include(GNUInstallDirs)

# --- Third-party libraries: Debian packages, imported targets only -------------------------
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SUNDIALS 6.4 REQUIRED COMPONENTS cvodes arkode nvecserial sunmatrixdense sunlinsoldense
             sunnonlinsolfixedpoint)
find_package(NLopt REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(Threads REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
find_package(ZLIB REQUIRED)
# Model interchange (src/interop): urdfdom parses URDF (pkg-config: it has no namespaced CMake
# target; TinyXML and console_bridge come with it), MuJoCo 2.2 is the independent engine.
pkg_check_modules(URDFDOM REQUIRED IMPORTED_TARGET urdfdom tinyxml console_bridge)
find_package(mujoco 2.2 REQUIRED)
# Studies and verification across machines (study/distributed.h): Open MPI from Debian.
find_package(MPI REQUIRED COMPONENTS CXX)

# --- Provenance: version and git revision baked into the library ---------------------------
# generated/version.cc is written at build time, on every build, by cmake/git_revision.cmake, so
# that the revision is the source tree's HEAD as built (a commit after configuring counts), and
# "unknown" outside a git checkout. The file is rewritten only when its text changes: an
# unchanged revision recompiles and relinks nothing. The symbolic output makes the command run
# on every build; its byproduct (the revision as text) lets Ninja see that nothing else changed
# (a Makefile build gets the right revision too, but recompiles version.cc every time).
add_custom_command(
  OUTPUT ${PROJECT_BINARY_DIR}/generated/version.cc ${PROJECT_BINARY_DIR}/generated/git_revision_check
  BYPRODUCTS ${PROJECT_BINARY_DIR}/generated/git_revision.txt
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -DINPUT=${PROJECT_SOURCE_DIR}/cmake/version.cc.in
          -DOUTPUT=${PROJECT_BINARY_DIR}/generated/version.cc
          -DREVISION_FILE=${PROJECT_BINARY_DIR}/generated/git_revision.txt
          -DPROJECT_VERSION=${PROJECT_VERSION}
          -P ${PROJECT_SOURCE_DIR}/cmake/git_revision.cmake
  DEPENDS ${PROJECT_SOURCE_DIR}/cmake/version.cc.in ${PROJECT_SOURCE_DIR}/cmake/git_revision.cmake
  COMMENT "Reading the git revision"
  VERBATIM)
set_source_files_properties(${PROJECT_BINARY_DIR}/generated/git_revision_check PROPERTIES SYMBOLIC TRUE)

# --- Model presets: the YAML files in problems/models are compiled into the library --------
set(BRACHIO_PRESETS table1 ladder-tuned swingup-tuned point-mass acromonk)
set(_preset_entries "")
foreach(preset IN LISTS BRACHIO_PRESETS)
  set(_file ${PROJECT_SOURCE_DIR}/problems/models/${preset}.yaml)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_file})
  file(READ ${_file} _text)
  string(APPEND _preset_entries
         "    {\"${preset}\", \"problems/models/${preset}.yaml\", R\"brachio_yaml(${_text})brachio_yaml\"},\n")
endforeach()
configure_file(cmake/presets.cc.in ${PROJECT_BINARY_DIR}/generated/presets.cc @ONLY)

set(BRACHIO_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
# Our own code uses only the MPL2-licensed parts of Eigen. A check on our targets (PRIVATE), not
# a condition imposed on projects that use the library: the public headers include Eigen/Core only.
set(BRACHIO_DEFINITIONS EIGEN_MPL2_ONLY)

# --- The library -----------------------------------------------------------------------------
add_library(brachio_core
  src/common/error.cc
  src/common/quantity.cc
  src/common/stop_signals.cc
  src/common/suggest.cc
  src/common/yaml_io.cc
  src/world/ladder.cc
  src/world/ladder_yaml.cc
  src/model/parameters.cc
  src/model/dynamics.cc
  src/model/model_io.cc
  src/control/target_dynamics.cc
  src/control/voltage_source.cc
  src/sim/friction.cc
  src/sim/cvodes_adapter.cc
  src/sim/arkode_adapter.cc
  src/sim/dopri5.cc
  src/sim/held_voltage_plant.cc
  src/sim/integrator.cc
  src/sim/simulator.cc
  src/sim/report.cc
  src/design/ladder.cc
  src/design/ladder_report.cc
  src/design/swingup.cc
  src/design/swingup_report.cc
  src/design/swingup_search.cc
  src/design/nlopt_adapter.cc
  src/design/ipopt_adapter.cc
  src/design/problem.cc
  src/config/law_config.cc
  src/config/controller_config.cc
  src/runtime/simulated_robot.cc
  src/runtime/estimator.cc
  src/runtime/supervisor.cc
  src/runtime/realtime.cc
  src/runtime/run.cc
  src/runtime/protocol.cc
  src/runtime/udp_link.cc
  src/study/study.cc
  src/study/uncertainty.cc
  src/study/verify.cc
  src/study/robust.cc
  src/study/distributed.cc
  src/study/capture_map.cc
  src/study/results_file.cc
  src/ident/motion_log.cc
  src/io/csv.cc
  src/io/atomic_file.cc
  src/io/hash.cc
  src/io/read_file.cc
  src/io/plot.cc
  src/viz/robot_figure.cc
  src/interop/urdf_import.cc
  src/interop/export.cc
  src/interop/mujoco_adapter.cc
  src/interop/crosscheck.cc
  src/ident/smoothing.cc
  src/ident/identify.cc
  src/ident/levenberg_marquardt.cc
  src/ident/output_error.cc
  src/ident/priors_file.cc
  src/ident/synthetic_log.cc
  src/ident/term_support.cc
  ${PROJECT_BINARY_DIR}/generated/presets.cc
  ${PROJECT_BINARY_DIR}/generated/version.cc
)
add_library(brachio::core ALIAS brachio_core)
set_target_properties(brachio_core PROPERTIES OUTPUT_NAME brachio EXPORT_NAME core)
target_include_directories(brachio_core PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# The library's internal headers (yaml-cpp readers, adapters) live beside its sources.
target_include_directories(brachio_core PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_compile_features(brachio_core PUBLIC cxx_std_17)
# PUBLIC: what the installed headers include (Eigen/Core, nlohmann/json.hpp). Everything else is
# PRIVATE; for the static library it still reaches the link line of consumers as
# $<LINK_ONLY:...>, which is why the package config finds those packages too.
target_link_libraries(brachio_core
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE MPI::MPI_CXX SUNDIALS::cvodes SUNDIALS::arkode SUNDIALS::nvecserial SUNDIALS::sunmatrixdense
          SUNDIALS::sunlinsoldense SUNDIALS::sunnonlinsolfixedpoint
          NLopt::nlopt PkgConfig::IPOPT yaml-cpp fmt::fmt
          ZLIB::ZLIB OpenSSL::Crypto
          PkgConfig::URDFDOM mujoco::mujoco
          Threads::Threads)
target_compile_options(brachio_core PRIVATE ${BRACHIO_WARNINGS})
set_source_files_properties(src/study/distributed.cc PROPERTIES COMPILE_DEFINITIONS BRACHIO_HAVE_MPI)
target_compile_definitions(brachio_core PRIVATE ${BRACHIO_DEFINITIONS})

# --- The command ------------------------------------------------------------------------------
add_executable(brachio src/cli/main.cc src/cli/cli_util.cc src/cli/identify_command.cc src/cli/simulate_command.cc src/cli/model_command.cc
  src/cli/design_command.cc src/cli/config_command.cc src/cli/study_command.cc
  src/cli/design_flags.cc src/cli/map_command.cc src/cli/run_command.cc src/cli/verify_command.cc src/cli/animate_command.cc
  src/cli/crosscheck_command.cc src/cli/formats_command.cc src/cli/bounded_work.cc)
target_link_libraries(brachio PRIVATE brachio::core CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt)
target_compile_options(brachio PRIVATE ${BRACHIO_WARNINGS})
target_compile_definitions(brachio PRIVATE ${BRACHIO_DEFINITIONS})

# The emulator shares the command's flag helpers (quantities with units, parse errors).
add_executable(brachio-emulator src/emulator/main.cc src/cli/cli_util.cc)
target_include_directories(brachio-emulator PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(brachio-emulator PRIVATE brachio::core CLI11::CLI11 fmt::fmt)
target_compile_options(brachio-emulator PRIVATE ${BRACHIO_WARNINGS})
target_compile_definitions(brachio-emulator PRIVATE ${BRACHIO_DEFINITIONS})

# --- Notebooks (the report), tests and benchmarks ----------------------------------------------
if(BRACHIO_BUILD_NOTEBOOKS)
  add_subdirectory(notebooks-cpp)
endif()
if(BRACHIO_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(BRACHIO_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(BRACHIO_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()

# --- Install: library, headers, command, presets, package config -----------------------------
install(TARGETS brachio_core EXPORT brachioTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS brachio brachio-emulator RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# include/brachio holds the public headers only; the internal ones (src/<layer>/*_internal.h)
# are not installed.
install(DIRECTORY include/brachio DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.h")
install(DIRECTORY problems DESTINATION ${CMAKE_INSTALL_DATADIR}/brachio)
install(EXPORT brachioTargets NAMESPACE brachio:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/brachio)
# The same targets for the build tree: -Dbrachio_DIR=<this build directory> finds them there.
export(EXPORT brachioTargets NAMESPACE brachio:: FILE ${PROJECT_BINARY_DIR}/brachioTargets.cmake)
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/brachioConfig.cmake.in
  ${PROJECT_BINARY_DIR}/brachioConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/brachio)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/brachioConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/brachioConfig.cmake ${PROJECT_BINARY_DIR}/brachioConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/brachio)
