# Writes the library's provenance source at build time (cmake -P, run on every build):
# OUTPUT from INPUT (cmake/version.cc.in) with PROJECT_VERSION and the git revision of SOURCE_DIR
# (`git rev-parse --short=12 HEAD`; "unknown" outside a git checkout or without git), and the
# revision alone, with a newline, in REVISION_FILE. configure_file rewrites a file only when its
# text changes, so an unchanged revision recompiles and relinks nothing.
#
#   cmake -DSOURCE_DIR=... -DINPUT=.../version.cc.in -DOUTPUT=.../version.cc
#         -DREVISION_FILE=.../git_revision.txt -DPROJECT_VERSION=0.1.0 -P git_revision.cmake
cmake_minimum_required(VERSION 3.20)
foreach(_var SOURCE_DIR INPUT OUTPUT REVISION_FILE PROJECT_VERSION)
  if(NOT DEFINED ${_var})
    message(FATAL_ERROR "git_revision.cmake: -D${_var}=... is missing")
  endif()
endforeach()

execute_process(COMMAND git rev-parse --short=12 HEAD
                WORKING_DIRECTORY ${SOURCE_DIR}
                OUTPUT_VARIABLE BRACHIO_GIT_REVISION OUTPUT_STRIP_TRAILING_WHITESPACE
                ERROR_QUIET RESULT_VARIABLE _git_rc)
if(NOT _git_rc EQUAL 0 OR BRACHIO_GIT_REVISION STREQUAL "")
  set(BRACHIO_GIT_REVISION "unknown")
endif()

configure_file(${INPUT} ${OUTPUT} @ONLY)
file(CONFIGURE OUTPUT ${REVISION_FILE} CONTENT "${BRACHIO_GIT_REVISION}\n")
