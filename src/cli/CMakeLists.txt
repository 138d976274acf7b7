# The glamr command line. Every cmd_*.cc registers its subcommands with a static
# CommandRegistrar (registry.h); every other .cc here is a helper they share.
#
# Start-up is paid per process, so the commands are split over several executables that each
# link only what their commands use (-Wl,--as-needed drops every shared library no linked
# object refers to):
#   build/glamr                 the entry point: --version and the cheap commands
#                               (GLAMR_CLI_LAUNCHER_PARTS: body, motion without preview) run
#                               in-process; anything else is exec'd into a helper below;
#   build/libexec/glamr/glamr-<name>
#                               helpers for the heavy commands (glamr_cli_helper below), and
#                               glamr-full with every cmd_*.cc (anything no other helper serves,
#                               `glamr --help`, new commands).
# A new cmd_<name>.cc is picked up by glamr-full without any change here.
file(GLOB cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(REMOVE_ITEM cli_sources ${CMAKE_CURRENT_SOURCE_DIR}/main.cc)
set(cli_libs)
foreach(lib glamr_core glamr_body glamr_motion glamr_nn_infer glamr_nn glamr_pipeline glamr_video glamr_synth glamr_render glamr_eval)
  if(TARGET ${lib})
    list(APPEND cli_libs ${lib})
  endif()
endforeach()

# Parts every executable has: registration, groups, option checks.
set(cli_base registry cli_groups options)
# The launcher's own commands (see below).
set(GLAMR_CLI_LAUNCHER_PARTS cmd_body cmd_motion)
# What a part links when it is not everything: LibTorch's imported targets force themselves
# into a binary (-Wl,--no-as-needed), so a cheap part must not even name them.
set(cli_part_libs_default ${cli_libs})
foreach(part ${cli_base} ${GLAMR_CLI_LAUNCHER_PARTS})
  set(cli_part_libs_${part} glamr_motion)
endforeach()
# glamr run: the pipeline with the torch-free networks (glamr_nn_infer), never LibTorch.
set(cli_part_libs_cmd_run glamr_pipeline glamr_nn_infer glamr_video)
set(cli_part_libs_steps glamr_pipeline glamr_nn_infer glamr_video)
set(cli_part_libs_cmd_render glamr_render)
set(cli_part_libs_cmd_render_result glamr_render)

# One object library per source file (glamr_cli_<stem>), so that each executable takes the
# parts it needs and the static registrars in them are always linked.
set(cli_parts)
foreach(src ${cli_sources})
  get_filename_component(stem ${src} NAME_WE)
  add_library(glamr_cli_${stem} OBJECT ${src})
  if(DEFINED cli_part_libs_${stem})
    target_link_libraries(glamr_cli_${stem} PUBLIC ${cli_part_libs_${stem}} CLI11::CLI11)
  else()
    target_link_libraries(glamr_cli_${stem} PUBLIC ${cli_part_libs_default} CLI11::CLI11)
  endif()
  target_include_directories(glamr_cli_${stem} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(glamr_cli_${stem} PRIVATE GLAMR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  glamr_warnings(glamr_cli_${stem})
  list(APPEND cli_parts ${stem})
endforeach()
set(GLAMR_CLI_LIBEXEC "libexec/glamr")  # helpers' folder, relative to build/glamr
set(GLAMR_CLI_ROUTES "")                # "command=helper;..." for the launcher

# main.cc compiled once for every helper (they build it with the same flags; only the launcher
# has its own defines): CLI11 makes it one of the slowest files to compile.
add_library(glamr_cli_helper_main OBJECT ${CMAKE_CURRENT_SOURCE_DIR}/main.cc)
target_link_libraries(glamr_cli_helper_main PRIVATE CLI11::CLI11)
target_include_directories(glamr_cli_helper_main PRIVATE ${PROJECT_SOURCE_DIR})
glamr_warnings(glamr_cli_helper_main)

# glamr_cli_executable(TARGET OUTPUT_DIR MAIN PARTS...): MAIN (main.cc, or the helpers' shared
# object library glamr_cli_helper_main) plus the named parts.
function(glamr_cli_executable target dir main)
  if(main STREQUAL "main.cc")
    add_executable(${target} ${CMAKE_CURRENT_SOURCE_DIR}/main.cc)
  else()
    add_executable(${target})
    target_link_libraries(${target} PRIVATE ${main})
  endif()
  foreach(part ${cli_base} ${ARGN})
    target_link_libraries(${target} PRIVATE glamr_cli_${part})
  endforeach()
  target_link_libraries(${target} PRIVATE CLI11::CLI11)
  target_link_options(${target} PRIVATE -Wl,--as-needed)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR})
  glamr_warnings(${target})
  set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${dir})
endfunction()

# glamr_cli_helper(NAME COMMANDS cmd... PARTS part...): build/libexec/glamr/glamr-NAME serving
# the top-level commands COMMANDS with the given parts (file stems of this folder).
function(glamr_cli_helper name)
  cmake_parse_arguments(H "" "" "COMMANDS;PARTS" ${ARGN})
  glamr_cli_executable(glamr-${name} ${PROJECT_BINARY_DIR}/${GLAMR_CLI_LIBEXEC} glamr_cli_helper_main
                       ${H_PARTS})
  add_dependencies(glamr glamr-${name})
  set(routes ${GLAMR_CLI_ROUTES})
  foreach(cmd ${H_COMMANDS})
    list(APPEND routes "${cmd}=glamr-${name}")
  endforeach()
  set(GLAMR_CLI_ROUTES ${routes} PARENT_SCOPE)
endfunction()

# The launcher: the cheap commands only (core, body, motion; no LibTorch, OpenCV, Ceres,
# Embree or GL).
glamr_cli_executable(glamr ${PROJECT_BINARY_DIR} main.cc ${GLAMR_CLI_LAUNCHER_PARTS})

# Heavy commands, each helper with what its commands use. `glamr-full` has everything and
# serves whatever is not routed elsewhere.
glamr_cli_helper(run COMMANDS run PARTS cmd_run steps)  # no LibTorch (see cli_part_libs_steps)
glamr_cli_helper(render COMMANDS render PARTS cmd_render cmd_render_result)  # OpenCV, GL
set(full_parts ${cli_parts})
list(REMOVE_ITEM full_parts ${cli_base})
glamr_cli_helper(full PARTS ${full_parts})

list(JOIN GLAMR_CLI_ROUTES "," routes)
target_compile_definitions(glamr PRIVATE GLAMR_CLI_LAUNCHER=1 GLAMR_CLI_LIBEXEC="${GLAMR_CLI_LIBEXEC}"
                                         GLAMR_CLI_ROUTES="${routes}")
