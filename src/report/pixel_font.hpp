// A tiny 3 x 5 pixel font (coxa's own) so that the PNG figures carry their numbers and axis
// labels: digits, A-Z (lower case drawn as upper case) and a little punctuation; any other
// character is drawn as a space.
#pragma once
#include <array>
#include <cstdint>

namespace coxa::report {

// Five rows, top first; bit 2 = left column, bit 0 = right column. All zero = blank.
std::array<std::uint8_t, 5> glyph(char c);

}  // namespace coxa::report
