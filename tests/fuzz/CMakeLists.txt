# Fuzz targets (native/README.md, "Tests"; run them with tools/fuzz). Each target's source is
# built as:
#  - fuzz_NAME, a libFuzzer program, when LUMITREE_FUZZ is ON (tools/fuzz's clang build);
#  - fuzz_replay_NAME, always: it runs the target once over every file of its seed corpus and of
#    the crashes kept as regressions, registered with CTest, so a fixed crash stays fixed.
function(lumitree_fuzz_target name)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  set(corpus ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  set(regressions ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
  if(LUMITREE_FUZZ)
    add_executable(fuzz_${name} ${name}_fuzz.cc)
    target_link_libraries(fuzz_${name} PRIVATE ${ARG_DEPS})
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    set_target_properties(fuzz_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
  endif()
  add_executable(fuzz_replay_${name} ${name}_fuzz.cc replay_main.cc)
  target_link_libraries(fuzz_replay_${name} PRIVATE ${ARG_DEPS})
  set_target_properties(fuzz_replay_${name}
    PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
  add_test(NAME fuzz_replay_${name} COMMAND fuzz_replay_${name} ${corpus} ${regressions})
endfunction()

lumitree_fuzz_target(dataset DEPS lumitree_io)
lumitree_fuzz_target(model DEPS lumitree_methods)
lumitree_fuzz_target(exr DEPS lumitree_io)
lumitree_fuzz_target(partition DEPS lumitree_lightfield)
lumitree_fuzz_target(part DEPS lumitree_methods)
