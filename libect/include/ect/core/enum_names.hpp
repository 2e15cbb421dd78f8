#pragma once
// Helper for `enum class` <-> string pairs. CLI flags and files use the same
// names, so each enum defines one table and both directions come from it.
#include <array>
#include <string>
#include <string_view>
#include <utility>

#include "ect/core/error.hpp"

namespace ect {

template <class E, std::size_t N>
std::string enum_to_string(const std::array<std::pair<E, std::string_view>, N>& table, E value) {
  for (const auto& [e, name] : table)
    if (e == value) return std::string(name);
  throw Error("internal: enum value without a name");
}

template <class E, std::size_t N>
E enum_from_string(const std::array<std::pair<E, std::string_view>, N>& table,
                   std::string_view text, std::string_view what) {
  std::string allowed;
  for (const auto& [e, name] : table) {
    if (name == text) return e;
    allowed += (allowed.empty() ? "" : "|") + std::string(name);
  }
  throw OptionError(std::string(what) + " = '" + std::string(text) + "' is not one of " + allowed);
}

}  // namespace ect
