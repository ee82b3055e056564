// `--label BONE=VALUE`: which label of an external segmentation is the femur or the pelvis.
#include <fmt/format.h>

#include <charconv>

#include "coxa/error.hpp"
#include "coxa/label_import.hpp"

namespace coxa {

namespace {

bool all_digits(const std::string& text) {
  return !text.empty() && text.find_first_not_of("0123456789") == std::string::npos;
}

}  // namespace

void add_label_option(const std::string& text, LabelImportOptions& options) {
  const std::string expected =
      "expected BONE=VALUE with BONE femur or pelvis and VALUE a label number (>= 1) or a "
      "segment name, e.g. --label femur=76";
  const auto eq = text.find('=');
  if (eq == std::string::npos)
    throw ConfigError(fmt::format("--label '{}' has no '='; {}", text, expected));
  const std::string bone = text.substr(0, eq), value = text.substr(eq + 1);
  std::optional<LabelChoice>* target = nullptr;
  if (bone == "femur") target = &options.femur;
  else if (bone == "pelvis") target = &options.pelvis;
  else
    throw ConfigError(fmt::format("--label '{}': '{}' is not a bone; {}", text, bone, expected));
  if (*target)
    throw ConfigError(fmt::format("--label '{}': the {} label is already given as '{}'; expected "
                                  "each bone at most once", text, bone, (*target)->text()));
  if (value.empty())
    throw ConfigError(fmt::format("--label '{}' gives no value; {}", text, expected));
  LabelChoice choice;
  // Why the first character decides: "1.5" or "-3" is a mistyped number, not a name.
  const bool numeric = std::string("0123456789+-.").find(value.front()) != std::string::npos;
  if (numeric) {
    std::int64_t number = 0;
    const auto [ptr, ec] = std::from_chars(value.data(), value.data() + value.size(), number);
    if (!all_digits(value) || ec != std::errc() || ptr != value.data() + value.size() ||
        number < 1)
      throw ConfigError(fmt::format("--label '{}': '{}' is not a whole label number >= 1 (0 "
                                    "is the background; names begin with a letter); {}",
                                    text, value, expected));
    choice.value = number;
  } else {
    // A segment name: printable text without the characters that separate options.
    for (const unsigned char c : value)
      if (c < 0x20 || c == 0x7f || c == ',' || c == '=')
        throw ConfigError(fmt::format("--label '{}': the segment name '{}' holds a control "
                                      "character, ',' or '='; {}", text, value, expected));
    choice.name = value;
  }
  *target = choice;
}

}  // namespace coxa
