#include <gtest/gtest.h>

#include "known_answer_world.hpp"

TEST(KnownAnswerPhantoms, Measure) { ASSERT_GT(ect::testing::world().results.size(), 0u); }
