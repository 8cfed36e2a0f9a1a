// ncurses key codes -> the view-model's key codes (no terminal is opened).
#include "terminal.hpp"

#include <curses.h>
#include <gtest/gtest.h>

#include <optional>

#include "helmtune/ground/view_model.hpp"

namespace helmtune::ground {
namespace {

TEST(MapKey, CursorEnterEscapeBackspaceAndTab) {
  EXPECT_EQ(map_key(KEY_UP), std::optional<int>(kKeyUp));
  EXPECT_EQ(map_key(KEY_DOWN), std::optional<int>(kKeyDown));
  EXPECT_EQ(map_key(KEY_ENTER), std::optional<int>(kKeyEnter));
  EXPECT_EQ(map_key('\n'), std::optional<int>(kKeyEnter));
  EXPECT_EQ(map_key('\r'), std::optional<int>(kKeyEnter));
  EXPECT_EQ(map_key(27), std::optional<int>(kKeyEscape));
  EXPECT_EQ(map_key(KEY_BACKSPACE), std::optional<int>(kKeyBackspace));
  EXPECT_EQ(map_key(127), std::optional<int>(kKeyBackspace));
  EXPECT_EQ(map_key(8), std::optional<int>(kKeyBackspace));
  EXPECT_EQ(map_key('\t'), std::optional<int>(kKeyTab));
}

TEST(MapKey, PrintableCharactersPassUnchanged) {
  EXPECT_EQ(map_key(' '), std::optional<int>(32));
  EXPECT_EQ(map_key('a'), std::optional<int>(97));
  EXPECT_EQ(map_key('~'), std::optional<int>(126));
}

TEST(MapKey, OtherKeysAreNotTaken) {
  EXPECT_EQ(map_key(KEY_RESIZE), std::nullopt);
  EXPECT_EQ(map_key(KEY_LEFT), std::nullopt);
  EXPECT_EQ(map_key(KEY_F(1)), std::nullopt);
  EXPECT_EQ(map_key(0), std::nullopt);
  EXPECT_EQ(map_key(31), std::nullopt);
  EXPECT_EQ(map_key(200), std::nullopt);
  EXPECT_EQ(map_key(-1), std::nullopt);
}

}  // namespace
}  // namespace helmtune::ground
