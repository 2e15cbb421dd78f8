#pragma once
// expect_error: runs `f`, expecting an exception of type E whose message contains every needle.
#include <gtest/gtest.h>

#include <initializer_list>
#include <string>

#include "ect/core/error.hpp"

namespace ect::test {

template <class E = ect::Error, class F>
void expect_error(F&& f, std::initializer_list<std::string> needles) {
  try {
    f();
    ADD_FAILURE() << "no exception";
  } catch (const E& e) {
    const std::string msg = e.what();
    for (const auto& n : needles) EXPECT_NE(msg.find(n), std::string::npos) << "'" << n << "' not in: " << msg;
  }
}

}  // namespace ect::test
