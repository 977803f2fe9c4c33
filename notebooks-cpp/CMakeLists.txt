# The notebooks: literate C++ programs, one per figure or study, and the report built from them.
#   cmake --build build --target report      runs every notebook, writes report/ (index.md,
#                                           index.html, figures) and refreshes docs/images/
# The notebooks' `//!` comments are the report's text; brachio-report fills in what they ran.

add_library(brachio_notebook STATIC notebook.cc)
target_include_directories(brachio_notebook PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(brachio_notebook PUBLIC brachio::core nlohmann_json::nlohmann_json PRIVATE fmt::fmt)
target_compile_options(brachio_notebook PRIVATE ${BRACHIO_WARNINGS})
target_compile_definitions(brachio_notebook PRIVATE ${BRACHIO_DEFINITIONS})

# In report order.
set(BRACHIO_NOTEBOOKS
  fig04_sine_response
  fig05_06_ladder
  fig07_09_swingup
  fig10_11_locomotion
  omega_vs_spacing
  uneven_ladder
  swingup_capture_map
  robustness
  identification
)
set(_notebook_targets "")
set(_notebook_sources "")
foreach(nb IN LISTS BRACHIO_NOTEBOOKS)
  add_executable(notebook_${nb} ${nb}.cc)
  target_link_libraries(notebook_${nb} PRIVATE brachio_notebook brachio::core fmt::fmt)
  target_compile_options(notebook_${nb} PRIVATE ${BRACHIO_WARNINGS})
  target_compile_definitions(notebook_${nb} PRIVATE ${BRACHIO_DEFINITIONS})
  list(APPEND _notebook_targets notebook_${nb})
  if(nb STREQUAL "robustness" OR nb STREQUAL "identification" OR nb STREQUAL "uneven_ladder")  # they read problems/ (and ../shared/data/)
    target_compile_definitions(notebook_${nb} PRIVATE BRACHIO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  endif()
  list(APPEND _notebook_sources ${CMAKE_CURRENT_SOURCE_DIR}/${nb}.cc)
endforeach()

# index.html: CommonMark with GFM tables through libcmark-gfm (its pkg-config file links the
# extensions library too; Debian ships no CMake config for it).
pkg_check_modules(CMARK_GFM REQUIRED IMPORTED_TARGET libcmark-gfm)
add_executable(brachio-report report.cc markdown_html.cc)
target_link_libraries(brachio-report PRIVATE brachio::core nlohmann_json::nlohmann_json fmt::fmt PkgConfig::CMARK_GFM)
target_compile_options(brachio-report PRIVATE ${BRACHIO_WARNINGS})
target_compile_definitions(brachio-report PRIVATE ${BRACHIO_DEFINITIONS})

# One script runs them all (also used by the test suite in fast mode).
set(BRACHIO_NOTEBOOK_BIN_DIR ${CMAKE_CURRENT_BINARY_DIR} PARENT_SCOPE)
set(BRACHIO_NOTEBOOK_SOURCES ${_notebook_sources} PARENT_SCOPE)
set(BRACHIO_NOTEBOOK_NAMES ${BRACHIO_NOTEBOOKS} PARENT_SCOPE)
string(REPLACE ";" "," _names "${BRACHIO_NOTEBOOKS}")
add_custom_target(report
  COMMAND ${CMAKE_COMMAND} -DBIN=${CMAKE_CURRENT_BINARY_DIR} -DSRC=${CMAKE_CURRENT_SOURCE_DIR}
          -DNAMES=${_names} -DOUT=${PROJECT_SOURCE_DIR}/report -DDOCS=${PROJECT_SOURCE_DIR}/docs/images -DFAST=OFF
          -P ${CMAKE_CURRENT_SOURCE_DIR}/run_notebooks.cmake
  DEPENDS ${_notebook_targets} brachio-report
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
  COMMENT "Running the notebooks and writing report/"
  USES_TERMINAL)
