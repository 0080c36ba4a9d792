# The `fge` command line: one file per subcommand. A subcommand whose file exists (and whose
# library is part of this build) is built in, and main() registers it by its FGE_HAVE_* define.
set(fge_cli_sources fge/main.cpp fge/depth_input.cpp fge/cmd_grasp.cpp)
set(fge_cli_libs fge_pipeline CLI11::CLI11)
set(fge_cli_defines "")

macro(fge_cli_command file library define)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fge/${file} AND TARGET ${library})
    list(APPEND fge_cli_sources fge/${file})
    list(APPEND fge_cli_libs ${library})
    list(APPEND fge_cli_defines ${define})
  endif()
endmacro()

fge_cli_command(cmd_render.cpp fge_raycast_sensor FGE_HAVE_RENDER_COMMAND)
fge_cli_command(cmd_gen.cpp fge_datasets FGE_HAVE_GEN_COMMAND)
fge_cli_command(cmd_demo.cpp fge_analysis FGE_HAVE_DEMO_COMMAND)  # judges its grasps
fge_cli_command(cmd_merge.cpp fge_datasets FGE_HAVE_MERGE_COMMAND)
fge_cli_command(cmd_compare.cpp fge_analysis FGE_HAVE_COMPARE_COMMAND)
fge_cli_command(cmd_eval.cpp fge_analysis FGE_HAVE_EVAL_COMMAND)
fge_cli_command(cmd_regress.cpp fge_analysis FGE_HAVE_REGRESS_COMMAND)

# Compiled once as objects: `fge` is these objects, and the tests link them again with a
# test-only kernel (tests/apps: fge_with_failing_kernel).
add_library(fge_cli_objects OBJECT ${fge_cli_sources})
target_link_libraries(fge_cli_objects PUBLIC ${fge_cli_libs} fge_opencv)
target_compile_definitions(fge_cli_objects PRIVATE ${fge_cli_defines} FGE_VERSION="${PROJECT_VERSION}"
  FGE_GRIPPER_DIR="${PROJECT_SOURCE_DIR}/grippers")
add_executable(fge $<TARGET_OBJECTS:fge_cli_objects>)
target_link_libraries(fge PRIVATE ${fge_cli_libs} fge_opencv)
# The binary lands at build/fge so the README's commands stay short.
set_target_properties(fge PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
