// A tiny JSON object writer for --json summaries (flat keys, nested objects, arrays of
// numbers or strings). Non-finite numbers become null, as JSON has no NaN.
#pragma once
#include <fmt/format.h>

#include <cmath>
#include <string>
#include <vector>

namespace coxa {

class JsonObject {
 public:
  JsonObject& num(const std::string& key, double v) {
    return raw(key, std::isfinite(v) ? fmt::format("{}", v) : "null");
  }
  JsonObject& integer(const std::string& key, long long v) { return raw(key, fmt::format("{}", v)); }
  JsonObject& str(const std::string& key, const std::string& v) { return raw(key, quote(v)); }
  JsonObject& boolean(const std::string& key, bool v) { return raw(key, v ? "true" : "false"); }
  JsonObject& null(const std::string& key) { return raw(key, "null"); }
  JsonObject& array(const std::string& key, const std::vector<double>& v) {
    std::string s = "[";
    for (std::size_t i = 0; i < v.size(); ++i)
      s += (i ? ", " : "") + (std::isfinite(v[i]) ? fmt::format("{}", v[i]) : std::string("null"));
    return raw(key, s + "]");
  }
  JsonObject& strings(const std::string& key, const std::vector<std::string>& v) {
    std::string s = "[";
    for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + quote(v[i]);
    return raw(key, s + "]");
  }
  JsonObject& object(const std::string& key, const JsonObject& o) { return raw(key, o.text()); }
  std::string text() const { return "{" + body_ + "}"; }

  static std::string quote(const std::string& v) {
    std::string s = "\"";
    for (char c : v) {
      switch (c) {
        case '"': s += "\\\""; break;
        case '\\': s += "\\\\"; break;
        case '\n': s += "\\n"; break;
        case '\t': s += "\\t"; break;
        default:
          if (static_cast<unsigned char>(c) < 0x20) s += fmt::format("\\u{:04x}", c);
          else s += c;
      }
    }
    return s + "\"";
  }

 private:
  JsonObject& raw(const std::string& key, const std::string& value) {
    if (!body_.empty()) body_ += ", ";
    body_ += quote(key) + ": " + value;
    return *this;
  }
  std::string body_;
};

}  // namespace coxa
