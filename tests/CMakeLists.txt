include(GoogleTest)

# glamr_test(NAME SOURCES... DEPS ...): one GoogleTest binary, discovered by ctest.
function(glamr_test name)
  cmake_parse_arguments(T "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_DEPS} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE GLAMR_SHARED_DIR="${GLAMR_SHARED_DIR}"
                                              GLAMR_BINARY_DIR="${PROJECT_BINARY_DIR}"
                                              GLAMR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  glamr_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${name})
endfunction()

glamr_test(core_test SOURCES core/rotation_test.cc core/npy_test.cc core/config_test.cc DEPS glamr_core)
glamr_test(body_test SOURCES body/body_model_test.cc body/default_body_test.cc DEPS glamr_body)
glamr_test(cli_test SOURCES cli/cli_test.cc DEPS glamr_core)
add_dependencies(cli_test glamr)
