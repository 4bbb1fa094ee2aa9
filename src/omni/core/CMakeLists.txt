omni_layer(core DEPS Eigen3::Eigen ${OpenCV_LIBS} yaml-cpp fmt::fmt spdlog::spdlog Threads::Threads)
# The OpenCV targets carry these include folders themselves; in the build tree they are SYSTEM.
target_include_directories(omni_core SYSTEM PUBLIC "$<BUILD_INTERFACE:${OpenCV_INCLUDE_DIRS}>")
# The roots of the shipped files (models/, scenarios/, data/) after the installed tree beside the
# executable: the source tree, then the configured install prefix (core/shipped_files.hpp).
target_compile_definitions(omni_core PRIVATE OMNI_SOURCE_ROOT="${CMAKE_SOURCE_DIR}"
  OMNI_INSTALL_SHARE_ROOT="${CMAKE_INSTALL_FULL_DATADIR}/omnistereo")
