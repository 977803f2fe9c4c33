# Builds and runs tests/consumer against brachio as a package (the package.* tests).
#   MODE=install     installs BUILD into PREFIX (cmake --install) and finds brachio there
#   MODE=build-tree  finds brachio in BUILD itself (its export() of brachioTargets)
# Other variables: BUILD (brachio's build directory, already built), CONFIG (its build type),
# SRC (tests/consumer), WORK (the consumer's build directory), GENERATOR, MAKE_PROGRAM, CXX.
# Nothing of brachio is rebuilt: the install copies what the build made.

function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
  if(NOT rc EQUAL 0)
    string(REPLACE ";" " " command "${ARGN}")
    message(FATAL_ERROR "${command}\nfailed (${rc}):\n${out}")
  endif()
endfunction()

file(REMOVE_RECURSE ${WORK})
set(find_args -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF)
if(MODE STREQUAL "install")
  file(REMOVE_RECURSE ${PREFIX})
  run(${CMAKE_COMMAND} --install ${BUILD} --prefix ${PREFIX} --config ${CONFIG})
  # Installed: the public headers only, each including nothing but the standard library, Eigen,
  # nlohmann/json and other brachio headers (no system socket headers, no internal headers).
  file(GLOB_RECURSE headers ${PREFIX}/include/*)
  if(NOT headers)
    message(FATAL_ERROR "no headers installed under ${PREFIX}/include")
  endif()
  foreach(header IN LISTS headers)
    if(header MATCHES "_internal\\.h$")
      message(FATAL_ERROR "internal header installed: ${header}")
    endif()
    file(STRINGS ${header} includes REGEX "^[ \t]*#[ \t]*include")
    foreach(line IN LISTS includes)
      if(NOT line MATCHES "^[ \t]*#[ \t]*include[ \t]+(<[a-z_]+>|<Eigen/[A-Za-z]+>|<nlohmann/json\\.hpp>|\"brachio/[a-z_/]+\\.h\")")
        message(FATAL_ERROR "${header}: an installed header includes something outside the "
                            "package's interface: ${line}")
      endif()
    endforeach()
  endforeach()
  list(APPEND find_args -DCMAKE_PREFIX_PATH=${PREFIX})
  set(expected_dir ${PREFIX})
elseif(MODE STREQUAL "build-tree")
  list(APPEND find_args -Dbrachio_DIR=${BUILD})
  set(expected_dir ${BUILD})
else()
  message(FATAL_ERROR "MODE must be install or build-tree, not '${MODE}'")
endif()

run(${CMAKE_COMMAND} -S ${SRC} -B ${WORK} -G ${GENERATOR} -DCMAKE_MAKE_PROGRAM=${MAKE_PROGRAM}
    -DCMAKE_CXX_COMPILER=${CXX} -DCMAKE_BUILD_TYPE=${CONFIG} ${find_args})
# The consumer found this brachio, not another one on the machine.
file(STRINGS ${WORK}/CMakeCache.txt brachio_dir REGEX "^brachio_DIR:")
string(REGEX REPLACE "^[^=]*=" "" brachio_dir "${brachio_dir}")
string(FIND "${brachio_dir}" "${expected_dir}" at)
if(NOT at EQUAL 0)
  message(FATAL_ERROR "the consumer found brachio in '${brachio_dir}', not under ${expected_dir}")
endif()
run(${CMAKE_COMMAND} --build ${WORK})
execute_process(COMMAND ${WORK}/consumer RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the consumer failed (${rc})")
endif()
