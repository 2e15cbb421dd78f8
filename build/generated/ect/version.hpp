#pragma once
namespace ect {
inline constexpr const char* kVersion = "0.1.0";
}  // namespace ect
