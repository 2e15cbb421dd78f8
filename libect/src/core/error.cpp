#include "ect/core/error.hpp"

// The core module is header-heavy; this translation unit anchors the library.
namespace ect {
namespace {
[[maybe_unused]] const char* kCoreAnchor = "ect_core";
}
}  // namespace ect
