cmake_minimum_required(VERSION 3.22)
project(glamr_bench VERSION 0.1.0 LANGUAGES CXX C)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

include(cmake/GlamrDeps.cmake)

# -DGLAMR_SANITIZE=ON: everything built with AddressSanitizer and UndefinedBehaviorSanitizer (a
# build folder of its own: scripts/sanitize.sh uses build-asan/); any UB report is fatal.
option(GLAMR_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(GLAMR_SANITIZE)
  # -O1 after the build type's -O3 (the last -O wins): it halves the compile time of the
  # Eigen/Ceres-heavy files (global_opt.cc: 66 s against 140 s) so that CI can afford the
  # sanitized build, and it keeps the reports' stack traces close to the source.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g1 -O1)
  add_link_options(-fsanitize=address,undefined)
  # Eigen hands out its own aligned blocks under ASan (__SANITIZE_ADDRESS__) but plain malloc
  # blocks elsewhere; Debian's libceres.a, linked into the same binaries unsanitized, brings
  # out-of-line copies of Eigen's allocator of the second kind, and the linker may keep those
  # for our code too, whose inlined frees then expect the first (a heap-buffer-overflow report
  # in Eigen's handmade_aligned_free). One kind everywhere: malloc's, 16-byte aligned on glibc
  # x86-64 (and under ASan), which is all Eigen asks for without AVX.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()

# Warnings for our own code only; dependencies come in as SYSTEM includes.
function(glamr_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra)
endfunction()

# glamr_module(NAME DEPS ... PRIVATE_DEPS ...): one static library per module from every .cc in
# the calling folder; includes are written from the project root.
function(glamr_module name)
  cmake_parse_arguments(M "" "" "DEPS;PRIVATE_DEPS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
  add_library(${name} STATIC ${sources})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PUBLIC ${M_DEPS} PRIVATE ${M_PRIVATE_DEPS})
  glamr_warnings(${name})
endfunction()

set(GLAMR_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH "Shared material (mocap, body, notes)")
add_compile_definitions(GLAMR_VERSION="${PROJECT_VERSION}")

# Modules, in dependency order: core <- body <- motion <- nn, glamr <- synth, eval, render <- cli
# (src/video, the frames' image motion, needs core only; cli calls it).
# A module's library is glamr_<name> (src/glamr's is glamr_pipeline); its sources are every
# .cc in its folder.
foreach(dir src/core src/body src/motion src/nn src/glamr src/video synth render eval src/cli)
  if(EXISTS ${PROJECT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
