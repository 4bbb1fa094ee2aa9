# A program of one's own on the installed omnistereo library (docs/api.md). Standalone: it uses
# only the installed package, never the source tree.
#   cmake --install build --prefix $HOME/omni
#   cmake -S examples/stream_obstacles -B build-example -DCMAKE_PREFIX_PATH=$HOME/omni
#   cmake --build build-example
cmake_minimum_required(VERSION 3.25)
project(stream_obstacles LANGUAGES CXX)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Also finds OpenCV, Eigen, yaml-cpp, nlohmann_json, fmt, spdlog and Threads (find_dependency).
find_package(omnistereo 0.1 REQUIRED)

add_executable(stream_obstacles main.cpp)
# omnistereo::omnistereo is every layer; omnistereo::pipeline alone would do here. Either brings
# the include path, C++20 and the dependencies.
target_link_libraries(stream_obstacles PRIVATE omnistereo::omnistereo)
# The installed models of this very package, wherever it was installed or moved to.
target_compile_definitions(stream_obstacles PRIVATE OMNISTEREO_SHARE_DIR="${omnistereo_SHARE_DIR}")
