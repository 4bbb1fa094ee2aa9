cmake_minimum_required(VERSION 3.25)
project(omnistereo VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(OMNI_ASAN "Build with AddressSanitizer" OFF)
option(OMNI_UBSAN "Build with UndefinedBehaviorSanitizer" OFF)
option(OMNI_X86_64_V3 "Optimise for x86-64-v3 (AVX2, FMA); default is the portable x86-64-v2" OFF)
option(OMNI_WERROR "Treat warnings as errors" OFF)
option(OMNI_BUILD_TESTS "Build the GoogleTest suites" ON)
option(OMNI_BUILD_BENCH "Build the Google Benchmark suite" ON)
# libFuzzer harnesses (fuzz/), clang only, in a build folder of their own: `make fuzz`.
option(OMNI_FUZZ "Build the libFuzzer harnesses with ASan and UBSan (clang)" OFF)

include(GNUInstallDirs)
include(cmake/OmniWarnings.cmake)
include(cmake/OmniLayer.cmake)
if(OMNI_FUZZ)
  # Every library is instrumented for coverage and sanitizers; the harnesses link libFuzzer.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d videoio objdetect)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(Threads REQUIRED)

if(OMNI_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

# Layers, lowest first: a layer links only the layers listed before it (DESIGN.md).
set(OMNI_LAYERS core camera rectify stereo dem boost detect track classify io sim eval viz pipeline)
foreach(layer IN LISTS OMNI_LAYERS)
  if(EXISTS ${CMAKE_SOURCE_DIR}/src/omni/${layer}/CMakeLists.txt)
    add_subdirectory(src/omni/${layer})
  endif()
endforeach()

add_subdirectory(apps/omnistereo)
# Install rules and the CMake package (find_package(omnistereo), docs/api.md).
include(cmake/OmniInstall.cmake)
if(OMNI_FUZZ)
  add_subdirectory(fuzz)
endif()
if(OMNI_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
