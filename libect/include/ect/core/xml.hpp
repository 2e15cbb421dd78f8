#pragma once
// Text for XML attribute values and element content (SVG text, XDMF): the five special
// characters but the apostrophe (our attributes are double-quoted) as entities.
#include <string>

namespace ect {

inline std::string xml_escape(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

}  // namespace ect
