cmake_minimum_required(VERSION 3.25)
project(fsi LANGUAGES CXX VERSION 0.1.0)

# ---- build defaults -------------------------------------------------------
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(FSI_BUILD_TESTS "Build the test suite" ON)
option(FSI_BUILD_BENCH "Build the benchmarks" ON)
option(FSI_NATIVE "Tune for the build machine (-march=native)" ON)
option(FSI_SANITIZE "Build with address+undefined sanitizers (any report aborts the process)" OFF)
option(FSI_FUZZ "Build the libFuzzer harnesses tests/fuzz (clang only; implies FSI_SANITIZE; scripts/fuzz.sh)" OFF)
if(FSI_FUZZ)
  set(FSI_SANITIZE ON CACHE BOOL "" FORCE)
endif()
# Unity (jumbo) build of the libraries and programs: each target compiles its sources as one or two
# translation units, so the heavy headers (Eigen, nlohmann/json, toml++, zmq, FlatBuffers) are parsed
# once per target instead of once per file. It cuts the demo's compile time by a third
# (docs/flap-study.md, "First run"); tests and benchmarks stay one file per unit. A file whose
# file-local names clash with a sibling's carries SKIP_UNITY_BUILD_INCLUSION in its CMakeLists.txt.
option(FSI_UNITY_BUILD "Compile each library and program as one translation unit per target (faster fresh builds)" ON)
set(FSI_SANITIZE_OPT "-O1" CACHE STRING "Optimisation level of the FSI_SANITIZE build (replaces the build type's)")

add_compile_options(-Wall -Wextra -Wpedantic -Wno-unused-parameter)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # GCC 12 reports false positives inside Eigen's AVX-512 intrinsics with -march=native.
  add_compile_options(-Wno-maybe-uninitialized)
endif()
if(FSI_NATIVE)
  add_compile_options(-march=native)
endif()
if(FSI_SANITIZE)
  # .ci/run builds this into build-asan and runs the unit and integration labels: every
  # AddressSanitizer/LeakSanitizer report aborts (ASan's default), and -fno-sanitize-recover=all
  # makes every UndefinedBehaviorSanitizer report abort too, so a report fails its test.
  # -O1 -g keeps the build and the tests within CI's time (docs/reliability.md, "Sanitizers").
  foreach(cfg RELEASE RELWITHDEBINFO DEBUG MINSIZEREL)
    set(CMAKE_CXX_FLAGS_${cfg} "${FSI_SANITIZE_OPT} -g -DNDEBUG")
  endforeach()
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(FSI_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "FSI_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++ (scripts/fuzz.sh does)")
  endif()
  # coverage instrumentation of every library the harnesses reach; the harnesses link libFuzzer
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

# ---- dependencies (all from Debian packages, see ./fsi setup) --------------
find_package(PkgConfig REQUIRED)
find_package(Eigen3 3.4 REQUIRED CONFIG)
find_package(cppzmq REQUIRED CONFIG)
find_package(FlatBuffers REQUIRED CONFIG)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
find_package(tomlplusplus REQUIRED CONFIG)
find_package(CLI11 REQUIRED CONFIG)
find_package(nlohmann_json REQUIRED CONFIG)
find_package(OpenMP REQUIRED)
find_package(Threads REQUIRED)
if(FSI_BUILD_TESTS)
  find_package(GTest REQUIRED CONFIG)
  enable_testing()
  include(GoogleTest)
endif()
if(FSI_BUILD_BENCH)
  find_package(benchmark REQUIRED CONFIG)
endif()

# ---- the code's rooms ------------------------------------------------------
# Each folder owns its CMakeLists.txt; the order follows the dependency graph.
set(CMAKE_UNITY_BUILD ${FSI_UNITY_BUILD})
set(CMAKE_UNITY_BUILD_BATCH_SIZE 16)
foreach(dir protocol coupler fluid_solver structure_solver)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
# Cold code at -O1: the programs' main()s, their command-line parsing (CLI11), the launcher
# and the scene reader run once per process, so -O3 buys nothing there but compile time (about a
# fifth of these units' time; docs/flap-study.md, "First run"). No solver arithmetic lives in them.
option(FSI_COLD_O1 "Compile the run-once code (main()s, launcher, scene reader) at -O1" ON)
if(FSI_COLD_O1 AND NOT FSI_SANITIZE)
  foreach(t fsi-launch fsi-coupler fsi-fluid fsi-structure fsi_scene fsi_cli)
    if(TARGET ${t})
      target_compile_options(${t} PRIVATE -O1)
    endif()
  endforeach()
endif()
set(CMAKE_UNITY_BUILD OFF)  # tests and benchmarks: one unit per file (their helpers share names)
if(FSI_BUILD_TESTS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tests/CMakeLists.txt)
  add_subdirectory(tests)
endif()
if(FSI_BUILD_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
