omni_layer(core DEPS Eigen3::Eigen ${OpenCV_LIBS} yaml-cpp fmt::fmt spdlog::spdlog Threads::Threads)
target_include_directories(omni_core SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
