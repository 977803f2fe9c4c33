# libFuzzer targets, one per parser of user input (BRACHIO_BUILD_FUZZERS; scripts/fuzz builds
# and runs them). Clang only. The option instruments this build directory's library too
# (brachio_core gets -fsanitize=fuzzer-no-link,address,undefined), so configure it in a build
# directory of its own, as scripts/fuzz does with build-fuzz/:
#   CC=clang-14 CXX=clang++-14 cmake -S . -B build-fuzz -G Ninja -DBRACHIO_BUILD_FUZZERS=ON \
#     -DBRACHIO_BUILD_TESTS=OFF -DBRACHIO_BUILD_BENCHMARKS=OFF -DBRACHIO_BUILD_NOTEBOOKS=OFF

if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR
    "BRACHIO_BUILD_FUZZERS=ON needs Clang (libFuzzer), but the C++ compiler is "
    "${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION} (${CMAKE_CXX_COMPILER}). Configure a build "
    "directory of its own with CC=clang-14 CXX=clang++-14 (Debian packages clang-14 and libclang-rt-14-dev), "
    "or run scripts/fuzz.")
endif()
if(BRACHIO_BUILD_TESTS OR BRACHIO_BUILD_BENCHMARKS)
  message(WARNING "BRACHIO_BUILD_FUZZERS instruments the library of this whole build directory; "
                  "configure the fuzzers in a build directory of their own with tests and benchmarks OFF")
endif()

set(BRACHIO_FUZZ_SANITIZERS address,undefined)
# UBSan stops at its first report, so that libFuzzer counts it as a crash and keeps the input.
set(BRACHIO_FUZZ_FLAGS -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)

include(CheckCXXSourceCompiles)
set(CMAKE_REQUIRED_FLAGS "-fsanitize=fuzzer,${BRACHIO_FUZZ_SANITIZERS}")
set(CMAKE_REQUIRED_LINK_OPTIONS "-fsanitize=fuzzer,${BRACHIO_FUZZ_SANITIZERS}")
check_cxx_source_compiles(
  "#include <cstddef>\n#include <cstdint>\nextern \"C\" int LLVMFuzzerTestOneInput(const std::uint8_t*, std::size_t) { return 0; }"
  BRACHIO_HAVE_LIBFUZZER)
unset(CMAKE_REQUIRED_FLAGS)
unset(CMAKE_REQUIRED_LINK_OPTIONS)
if(NOT BRACHIO_HAVE_LIBFUZZER)
  message(FATAL_ERROR "${CMAKE_CXX_COMPILER} cannot link -fsanitize=fuzzer,${BRACHIO_FUZZ_SANITIZERS}: "
                      "install Clang's runtime libraries (Debian: libclang-rt-14-dev for clang-14)")
endif()

# The library under test, instrumented for coverage and the sanitizers (libFuzzer's main is
# linked into the fuzz executables only); whatever links it gets the sanitizer runtimes.
target_compile_options(brachio_core PRIVATE -fsanitize=fuzzer-no-link,${BRACHIO_FUZZ_SANITIZERS} ${BRACHIO_FUZZ_FLAGS})
target_link_options(brachio_core INTERFACE $<BUILD_INTERFACE:-fsanitize=${BRACHIO_FUZZ_SANITIZERS}>)

set(BRACHIO_FUZZ_TARGETS model config problem study voltage_csv scene protocol urdf uncertainty motion_log)
add_custom_target(brachio_fuzzers)
foreach(name IN LISTS BRACHIO_FUZZ_TARGETS)
  add_executable(fuzz_${name} fuzz_${name}.cc)
  target_link_libraries(fuzz_${name} PRIVATE brachio::core)
  target_compile_options(fuzz_${name} PRIVATE ${BRACHIO_WARNINGS} -fsanitize=fuzzer,${BRACHIO_FUZZ_SANITIZERS}
                                              ${BRACHIO_FUZZ_FLAGS})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,${BRACHIO_FUZZ_SANITIZERS})
  target_compile_definitions(fuzz_${name} PRIVATE ${BRACHIO_DEFINITIONS})
  add_dependencies(brachio_fuzzers fuzz_${name})
endforeach()
