#include "core/text.h"

#include <gtest/gtest.h>

#include "core/error.h"

namespace toi {

TEST(Text, SplitLinesSkipsBlankAndKeepsNumbers) {
  auto lines = split_lines("a b\n\n  \r\nc\r\nd");
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[0].number, 1);
  EXPECT_EQ(lines[1].number, 4);
  EXPECT_EQ(lines[1].text, "c");
  EXPECT_EQ(lines[2].number, 5);
}

TEST(Text, SplitFieldsOnWhitespace) {
  auto f = split_fields("  1\t2   3 ");
  ASSERT_EQ(f.size(), 3u);
  EXPECT_EQ(f[2], "3");
}

TEST(Text, ParseIntRefusesJunkAndNamesColumn) {
  EXPECT_EQ(parse_int("42", "f.txt", 3, "frame"), 42);
  EXPECT_EQ(parse_int("7.0", "f.txt", 3, "frame"), 7);
  try {
    parse_int("4x", "f.txt", 3, "frame");
    FAIL() << "expected toi::Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.file(), "f.txt");
    EXPECT_EQ(e.line(), 3);
    EXPECT_NE(std::string(e.what()).find("frame"), std::string::npos);
  }
  EXPECT_THROW(parse_int("7.5", "f", 1, "x"), Error);
}

TEST(Text, ParseDoubleRefusesNanAndInf) {
  EXPECT_DOUBLE_EQ(parse_double("1.5e2", "f", 1, "x"), 150.0);
  EXPECT_THROW(parse_double("nan", "f", 1, "x"), Error);
  EXPECT_THROW(parse_double("inf", "f", 1, "x"), Error);
  EXPECT_THROW(parse_double("", "f", 1, "x"), Error);
}

TEST(Text, ReadMissingFileNamesIt) {
  try {
    read_file("/nonexistent/file.txt");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/file.txt"), std::string::npos);
  }
}

}  // namespace toi
