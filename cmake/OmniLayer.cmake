# omni_layer(NAME DEPS <targets...>)
# One static library per layer folder: every *.cpp that is not *_test.cpp goes into omni_<NAME>;
# every *_test.cpp goes into the test executable omni_<NAME>_test, registered with CTest under
# names prefixed by the layer ("ctest -R stereo").
function(omni_layer name)
  cmake_parse_arguments(ARG "" "" "DEPS;TEST_DEPS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
  file(GLOB tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
  list(REMOVE_ITEM sources ${tests} "")
  if(sources)
    add_library(omni_${name} STATIC ${sources})
    target_include_directories(omni_${name} PUBLIC ${CMAKE_SOURCE_DIR}/src)
    target_link_libraries(omni_${name} PUBLIC ${ARG_DEPS} PRIVATE omni_flags)
  else()  # a header-only layer
    add_library(omni_${name} INTERFACE)
    target_include_directories(omni_${name} INTERFACE ${CMAKE_SOURCE_DIR}/src)
    target_link_libraries(omni_${name} INTERFACE ${ARG_DEPS})
  endif()
  if(OMNI_BUILD_TESTS AND tests)
    add_executable(omni_${name}_test ${tests})
    target_link_libraries(omni_${name}_test PRIVATE omni_${name} ${ARG_TEST_DEPS} GTest::gtest
                                                    GTest::gmock GTest::gtest_main omni_flags)
    target_compile_definitions(omni_${name}_test PRIVATE
      OMNI_SOURCE_DIR="${CMAKE_SOURCE_DIR}" OMNI_DATA_DIR="${CMAKE_SOURCE_DIR}/data")
    gtest_discover_tests(omni_${name}_test TEST_PREFIX "${name}." DISCOVERY_TIMEOUT 60
                         PROPERTIES ENVIRONMENT "OMNI_TEST_TMP=${CMAKE_BINARY_DIR}/test-tmp")
  endif()
endfunction()

# omni_existing_layers(VAR): the layer libraries that exist, lowest first (for executables that
# link everything: the CLI and the benchmarks).
function(omni_existing_layers var)
  set(out)
  foreach(layer IN LISTS OMNI_LAYERS)
    if(TARGET omni_${layer})
      list(APPEND out omni_${layer})
    endif()
  endforeach()
  set(${var} ${out} PARENT_SCOPE)
endfunction()
