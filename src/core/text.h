#pragma once
// Strict tokenising and number parsing shared by every text parser. Pure functions over text:
// each failure throws toi::Error naming the file, the line and what was expected.
#include <string>
#include <string_view>
#include <vector>

namespace toi {

// One non-empty, non-comment line of a text file with its 1-based line number.
struct TextLine {
  long number = 0;
  std::string_view text;
};

// Splits text into lines ('\n' or "\r\n"); skips lines that are empty or only whitespace.
std::vector<TextLine> split_lines(std::string_view text);

// Splits a line into fields separated by ASCII whitespace.
std::vector<std::string_view> split_fields(std::string_view line);

// Field parsers: the whole field must be a finite number (no NaN/Inf, no trailing junk).
// `what` names the column for the message, e.g. "frame".
long parse_int(std::string_view field, const std::string& file, long line, const char* what);
double parse_double(std::string_view field, const std::string& file, long line, const char* what);

// Reads a whole file; throws toi::Error(path, 0, "cannot open ...") when it cannot.
std::string read_file(const std::string& path);

}  // namespace toi
