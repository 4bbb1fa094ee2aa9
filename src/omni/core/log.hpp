#pragma once
// Logging on stderr (spdlog). Library code logs through these; the CLI sets the level.
#include <spdlog/spdlog.h>

namespace omni::log {

enum class Level { kDebug, kInfo, kWarn, kError, kOff };

// Installs the stderr logger (idempotent) and sets its level.
void init(Level level = Level::kInfo);

using spdlog::debug;
using spdlog::error;
using spdlog::info;
using spdlog::warn;

}  // namespace omni::log
