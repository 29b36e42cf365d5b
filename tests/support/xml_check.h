// A small XML 1.0 well-formedness checker for the tests of generated documents (SVG): elements
// nest and close, attribute values are quoted and unique per element, '<' never appears in text or
// attribute values, '&' only starts one of the five predefined entities or a character reference.
// It records every element with its attributes and its text (entities decoded), in document order.
#pragma once

#include <map>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace vigil::test {

struct XmlElement {
  std::string name;
  std::map<std::string, std::string> attributes;
  std::string text;  // the element's own character data, decoded
  int depth = 0;

  bool has_class(std::string_view cls) const {
    const auto it = attributes.find("class");
    if (it == attributes.end()) return false;
    std::string_view all = it->second;
    while (!all.empty()) {
      const std::size_t space = all.find(' ');
      if (all.substr(0, space) == cls) return true;
      if (space == std::string_view::npos) break;
      all.remove_prefix(space + 1);
    }
    return false;
  }
};

// Throws std::runtime_error describing the first violation and its byte offset.
inline std::vector<XmlElement> parse_xml(std::string_view doc) {
  std::vector<XmlElement> elements;
  std::vector<std::size_t> open;  // indices into elements
  std::size_t i = 0;
  int roots = 0;
  const auto fail = [&](const std::string& why) {
    throw std::runtime_error("not well-formed XML at byte " + std::to_string(i) + ": " + why);
  };
  const auto is_name_char = [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' || c == '_' ||
           c == ':' || c == '.';
  };
  const auto decode = [&](std::string_view s) {
    std::string out;
    for (std::size_t k = 0; k < s.size(); ++k) {
      if (s[k] == '<') fail("'<' in character data");
      if (s[k] != '&') {
        out += s[k];
        continue;
      }
      const std::size_t semi = s.find(';', k);
      if (semi == std::string_view::npos) fail("'&' without ';'");
      const std::string_view ent = s.substr(k + 1, semi - k - 1);
      if (ent == "amp") out += '&';
      else if (ent == "lt") out += '<';
      else if (ent == "gt") out += '>';
      else if (ent == "quot") out += '"';
      else if (ent == "apos") out += '\'';
      else if (ent.size() > 1 && ent[0] == '#') out += '?';
      else fail("unknown entity &" + std::string(ent) + ";");
      k = semi;
    }
    return out;
  };
  const auto skip_space = [&] {
    while (i < doc.size() && (doc[i] == ' ' || doc[i] == '\n' || doc[i] == '\t' || doc[i] == '\r')) ++i;
  };
  if (doc.substr(0, 5) == "<?xml") {
    const std::size_t end = doc.find("?>");
    if (end == std::string_view::npos) fail("unterminated XML declaration");
    i = end + 2;
  }
  while (i < doc.size()) {
    if (doc[i] != '<') {
      const std::size_t next = doc.find('<', i);
      const std::string_view text = doc.substr(i, next == std::string_view::npos ? doc.size() - i : next - i);
      if (open.empty()) {
        if (text.find_first_not_of(" \n\t\r") != std::string_view::npos) fail("text outside the root element");
      } else {
        elements[open.back()].text += decode(text);
      }
      i += text.size();
      continue;
    }
    if (doc.substr(i, 4) == "<!--") {
      const std::size_t end = doc.find("-->", i);
      if (end == std::string_view::npos) fail("unterminated comment");
      i = end + 3;
      continue;
    }
    if (doc.substr(i, 2) == "</") {
      i += 2;
      const std::size_t start = i;
      while (i < doc.size() && is_name_char(doc[i])) ++i;
      const std::string name(doc.substr(start, i - start));
      skip_space();
      if (i >= doc.size() || doc[i] != '>') fail("bad closing tag");
      ++i;
      if (open.empty() || elements[open.back()].name != name) fail("</" + name + "> closes nothing open");
      open.pop_back();
      continue;
    }
    ++i;
    const std::size_t start = i;
    while (i < doc.size() && is_name_char(doc[i])) ++i;
    if (i == start) fail("element without a name");
    XmlElement e;
    e.name = std::string(doc.substr(start, i - start));
    e.depth = static_cast<int>(open.size());
    if (open.empty() && ++roots > 1) fail("a second root element");
    bool self_closing = false;
    for (;;) {
      skip_space();
      if (i >= doc.size()) fail("unterminated tag");
      if (doc[i] == '>') {
        ++i;
        break;
      }
      if (doc.substr(i, 2) == "/>") {
        i += 2;
        self_closing = true;
        break;
      }
      const std::size_t a = i;
      while (i < doc.size() && is_name_char(doc[i])) ++i;
      if (i == a) fail("bad attribute name");
      const std::string attr(doc.substr(a, i - a));
      skip_space();
      if (i >= doc.size() || doc[i] != '=') fail("attribute " + attr + " without '='");
      ++i;
      skip_space();
      if (i >= doc.size() || (doc[i] != '"' && doc[i] != '\'')) fail("unquoted attribute " + attr);
      const char quote = doc[i++];
      const std::size_t end = doc.find(quote, i);
      if (end == std::string_view::npos) fail("unterminated attribute " + attr);
      if (!e.attributes.emplace(attr, decode(doc.substr(i, end - i))).second) fail("duplicate attribute " + attr);
      i = end + 1;
    }
    elements.push_back(std::move(e));
    if (!self_closing) open.push_back(elements.size() - 1);
  }
  if (!open.empty()) fail("<" + elements[open.back()].name + "> is never closed");
  if (roots != 1) fail("no root element");
  return elements;
}

inline std::vector<const XmlElement*> with_class(const std::vector<XmlElement>& elements, std::string_view name,
                                                 std::string_view cls) {
  std::vector<const XmlElement*> out;
  for (const XmlElement& e : elements)
    if (e.name == name && e.has_class(cls)) out.push_back(&e);
  return out;
}

}  // namespace vigil::test
