include(GoogleTest)

# One GoogleTest binary per folder of tests/: tests/<module>/*_test.cc -> <module>_test, linked
# against that module's library. tests/bench/*_bench.cc are benchmark programs (not run by ctest).
set(module_libs core glamr_core body glamr_body motion glamr_motion nn glamr_nn glamr glamr_pipeline
    video glamr_video synth glamr_synth render glamr_render eval glamr_eval cli glamr_core)

function(glamr_test_flags target)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(${target} PRIVATE GLAMR_SHARED_DIR="${GLAMR_SHARED_DIR}"
                                                GLAMR_BINARY_DIR="${PROJECT_BINARY_DIR}"
                                                GLAMR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  glamr_warnings(${target})
endfunction()

list(LENGTH module_libs n)
math(EXPR last "${n} - 1")
foreach(i RANGE 0 ${last} 2)
  math(EXPR j "${i} + 1")
  list(GET module_libs ${i} folder)
  list(GET module_libs ${j} lib)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*_test.cc)
  if(srcs AND TARGET ${lib})
    add_executable(${folder}_test ${srcs} ${CMAKE_CURRENT_SOURCE_DIR}/test_util.cc)
    target_link_libraries(${folder}_test PRIVATE ${lib} GTest::gtest GTest::gtest_main)
    glamr_test_flags(${folder}_test)
    gtest_discover_tests(${folder}_test DISCOVERY_TIMEOUT 120 PROPERTIES LABELS ${folder})
    if(TARGET glamr AND folder MATCHES "^(cli|glamr|motion|render)$")
      add_dependencies(${folder}_test glamr)  # some of these tests run the binary (test::GlamrBinary)
    endif()
  endif()
endforeach()

# -DGLAMR_BUILD_BENCH=OFF skips the benchmark programs (scripts/sanitize.sh does: no test runs
# them, and a sanitized build's timings mean nothing).
option(GLAMR_BUILD_BENCH "Build the benchmark programs in build/bench" ON)
set(bench_srcs)
if(GLAMR_BUILD_BENCH)
  file(GLOB bench_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*_bench.cc)
endif()
foreach(src ${bench_srcs})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  foreach(lib glamr_core glamr_body glamr_motion glamr_nn_infer glamr_nn glamr_pipeline glamr_video glamr_synth glamr_render glamr_eval)
    if(TARGET ${lib})
      target_link_libraries(${name} PRIVATE ${lib})
    endif()
  endforeach()
  glamr_test_flags(${name})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
endforeach()
if(TARGET glamr_test)
  target_link_libraries(glamr_test PRIVATE glamr_nn)  # fresh (seeded) networks: LibTorch
endif()
if(TARGET nn_test)
  # tests/nn/torch_free_test.cc compares the torch-free networks with LibTorch's and writes zips.
  target_link_libraries(nn_test PRIVATE ${TORCH_LIBRARIES} PkgConfig::LIBZIP)
endif()
if(TARGET render_test)
  target_link_libraries(render_test PRIVATE TinyGLTF::TinyGLTF)  # tests/render/gltf_export_test.cc reads files back
endif()
if(TARGET video_test)
  target_link_libraries(video_test PRIVATE ${OpenCV_LIBS})  # tests/video/background_shift_test.cc draws and writes frames
endif()
