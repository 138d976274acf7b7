# Fuzz targets (libFuzzer with AddressSanitizer and UndefinedBehaviorSanitizer) for every reader
# of outside input: BVH, ASF/AMC, npy/npz, AMASS npz, the YAML benchmark spec, obs/estimates npz
# glTF scenes and network weights files (.pt, read without LibTorch). A project of its own, built
# with clang by scripts/fuzz.sh in build-fuzz/; it compiles only the modules the readers need
# (core, body, motion and four single files), so
# LibTorch, Ceres, Embree and GL stay out.
cmake_minimum_required(VERSION 3.22)
project(glamr_fuzz LANGUAGES CXX C)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "fuzz/: configure with clang (CXX=clang++-14), libFuzzer is clang's")
endif()
get_filename_component(root ${PROJECT_SOURCE_DIR} DIRECTORY)

find_package(PkgConfig REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(ZLIB REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(OpenCV REQUIRED)
find_package(TinyGLTF REQUIRED)
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)

# Our code instrumented for coverage and checked by both sanitizers; any UB report aborts.
set(san -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -g -O1)
file(GLOB lib_sources ${root}/src/core/*.cc ${root}/src/body/*.cc ${root}/src/motion/*.cc)
add_library(glamr_fuzz_readers STATIC ${lib_sources} ${root}/synth/spec.cc ${root}/src/glamr/observations.cc
                                      ${root}/src/nn/weights_reader.cc
                                      ${root}/render/gltf_scene.cc)
target_include_directories(glamr_fuzz_readers PUBLIC ${root})
target_compile_options(glamr_fuzz_readers PUBLIC ${san} -fsanitize=fuzzer-no-link)
target_compile_definitions(glamr_fuzz_readers PUBLIC GLAMR_VERSION="fuzz"
                           PRIVATE GLAMR_DEFAULT_MOTION_DIR="${root}/scenes/motion"
                                   GLAMR_DEFAULT_BODY_SOURCE_SHA256="fuzz")
target_link_libraries(glamr_fuzz_readers PUBLIC Eigen3::Eigen yaml-cpp nlohmann_json::nlohmann_json ${OpenCV_LIBS}
                      TinyGLTF::TinyGLTF PkgConfig::LIBZIP ZLIB::ZLIB)
target_link_options(glamr_fuzz_readers PUBLIC -fsanitize=address,undefined)

file(GLOB targets ${PROJECT_SOURCE_DIR}/fuzz_*.cc)
foreach(src ${targets})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src} ${PROJECT_SOURCE_DIR}/fuzz_util.cc)
  target_link_libraries(${name} PRIVATE glamr_fuzz_readers)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endforeach()
