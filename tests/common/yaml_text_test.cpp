// PrepareYamlText: line ends normalised without changing the text's length (the fitted-model
// writer splices at yaml-cpp's byte offsets), control characters and deep nesting refused with
// the right line.
#include "common/yaml_text.hpp"

#include <gtest/gtest.h>

#include <string>

namespace ttfit {
namespace {

TEST(YamlText, CrlfKeepsTheLengthAndEveryOffset) {
  std::string text = "a: 1\r\nb: 2\r\rc: 3\n";
  const std::string before = text;
  EXPECT_FALSE(PrepareYamlText(text).has_value());
  EXPECT_EQ(text.size(), before.size());
  EXPECT_EQ(text, "a: 1 \nb: 2\n\nc: 3\n");  // CRLF -> " \n", each lone CR -> "\n"
  EXPECT_EQ(text.find("c: 3"), before.find("c: 3"));
}

TEST(YamlText, ControlCharacterNamedAtItsLine) {
  std::string text = "a: 1\nb: \x01\n";
  const auto p = PrepareYamlText(text);
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ(p->line, 2);
  EXPECT_EQ(p->message, "control character \\x01 in the file (write it as an escape in a double-quoted string)");
}

// A backslash before a line end inside a double-quoted scalar continues the line: the line end
// still counts, and a control character after a backslash is still refused.
TEST(YamlText, EscapesInDoubleQuotesNeitherHideLinesNorControlCharacters) {
  std::string text = "a: \"x\\\ny\"\nb: \x01\n";
  auto p = PrepareYamlText(text);
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ(p->line, 3);
  text = "a: \"x\\\x02\"\n";
  p = PrepareYamlText(text);
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ(p->line, 1);
  text = "a: \"q\\\"#[[[\"\nb: [1]\n";  // an escaped quote does not end the scalar
  EXPECT_FALSE(PrepareYamlText(text).has_value());
}

TEST(YamlText, NestingDeeperThanTheLimitIsRefused) {
  std::string ok = std::string(kMaxYamlNesting, '[') + std::string(kMaxYamlNesting, ']');
  ok = "a: " + ok + "\n";
  EXPECT_FALSE(PrepareYamlText(ok).has_value());
  std::string deep = "a: " + std::string(kMaxYamlNesting + 1, '[') + "\n";
  const auto p = PrepareYamlText(deep);
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ(p->message, "nesting deeper than 200 levels");
}

}  // namespace
}  // namespace ttfit
