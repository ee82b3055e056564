// Loading a config held as text rather than in a file: the config_toml attribute every output
// file stores (a header of its own so that the loaders' header, included everywhere, stays put).
#pragma once
#include <string>

#include "coxa/config.hpp"

namespace coxa {

// `text` loaded as a config file would be (the same 1 MiB bound, rules and messages); every
// error names `name` (e.g. "s.h5:/config_toml") and the line.
Config load_config_text(const std::string& text, const std::string& name);

}  // namespace coxa
