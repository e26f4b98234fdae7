# lumitree_library(NAME SOURCES ... DEPS ...): a library per concept folder, linked one way only.
function(lumitree_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(lumitree_${name} STATIC ${ARG_SOURCES})
  target_include_directories(lumitree_${name} PUBLIC ${PROJECT_SOURCE_DIR}/native)
  target_link_libraries(lumitree_${name} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
endfunction()

# lumitree_test(NAME SOURCES ... DEPS ...): one GoogleTest binary, registered with CTest.
function(lumitree_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} lumitree_test_main GTest::gtest GTest::gmock)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/native)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  add_test(NAME ${name} COMMAND ${name})
endfunction()
