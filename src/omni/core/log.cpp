#include "omni/core/log.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>

namespace omni::log {

void init(Level level) {
  static const bool installed = [] {
    auto logger = spdlog::stderr_color_mt("omnistereo");
    logger->set_pattern("%^[%L]%$ %v");
    spdlog::set_default_logger(logger);
    return true;
  }();
  (void)installed;
  switch (level) {
    case Level::kDebug: spdlog::set_level(spdlog::level::debug); break;
    case Level::kInfo: spdlog::set_level(spdlog::level::info); break;
    case Level::kWarn: spdlog::set_level(spdlog::level::warn); break;
    case Level::kError: spdlog::set_level(spdlog::level::err); break;
    case Level::kOff: spdlog::set_level(spdlog::level::off); break;
  }
}

}  // namespace omni::log
