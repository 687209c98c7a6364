// command_output: a command's standard output without trailing newlines; "" when it prints nothing.
#include <gtest/gtest.h>

#include "core/process.h"

namespace toi {
namespace {

TEST(CommandOutput, TrimsTrailingNewlinesAndSpacesOnly) {
  EXPECT_EQ(command_output("printf ' a b \\n\\n'"), " a b");
  EXPECT_EQ(command_output("printf 'line 1\\nline 2\\n'"), "line 1\nline 2");
}

TEST(CommandOutput, EmptyWhenTheCommandPrintsNothingOrFails) {
  EXPECT_EQ(command_output("true"), "");
  EXPECT_EQ(command_output("exit 3"), "");
  EXPECT_EQ(command_output("no-such-command-of-toi 2>/dev/null"), "");
}

}  // namespace
}  // namespace toi
