#include "config/xml_check.hpp"

#include <cctype>
#include <fstream>
#include <iterator>
#include <set>
#include <vector>

#include "config/config_node.hpp"

namespace pgpc {
namespace {

class XmlChecker {
 public:
  XmlChecker(std::string file, std::string text) : file_(std::move(file)), s_(std::move(text)) {}

  void run() {
    bool root_seen = false;
    while (skip_space(), i_ < s_.size()) {
      if (starts("<?")) {
        skip_past("?>", "a processing instruction is not closed");
      } else if (starts("<!--")) {
        comment();
      } else if (starts("<!DOCTYPE")) {
        skip_past(">", "the DOCTYPE is not closed");
      } else if (starts("<")) {
        if (root_seen) fail("a second root element");
        element();
        root_seen = true;
      } else {
        fail("text outside the root element");
      }
    }
    if (!root_seen) fail("no root element");
  }

 private:
  [[noreturn]] void fail(const std::string& reason) const {
    std::size_t line = 1;
    for (std::size_t j = 0; j < i_ && j < s_.size(); ++j)
      if (s_[j] == '\n') ++line;
    throw ConfigError(file_ + ": line " + std::to_string(line) +
                      ": not well-formed XML: " + reason);
  }
  bool starts(const char* p) const {
    return s_.compare(i_, std::char_traits<char>::length(p), p) == 0;
  }
  void skip_space() {
    while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_]))) ++i_;
  }
  void skip_past(const char* end, const char* reason) {
    const std::size_t at = s_.find(end, i_);
    if (at == std::string::npos) fail(reason);
    i_ = at + std::char_traits<char>::length(end);
  }
  void comment() {
    i_ += 4;
    const std::size_t at = s_.find("--", i_);
    if (at == std::string::npos || s_.compare(at, 3, "-->") != 0)
      fail("a comment is not closed by -->");
    i_ = at + 3;
  }
  static bool name_start(char c) {
    return std::isalpha(static_cast<unsigned char>(c)) || c == '_' || c == ':';
  }
  static bool name_char(char c) {
    return name_start(c) || std::isdigit(static_cast<unsigned char>(c)) || c == '-' || c == '.';
  }
  std::string name() {
    if (i_ >= s_.size() || !name_start(s_[i_])) fail("a name was expected");
    const std::size_t start = i_;
    while (i_ < s_.size() && name_char(s_[i_])) ++i_;
    return s_.substr(start, i_ - start);
  }
  void reference() {  // at '&'
    ++i_;
    if (i_ < s_.size() && s_[i_] == '#') {
      ++i_;
      const bool hex = i_ < s_.size() && s_[i_] == 'x';
      if (hex) ++i_;
      const std::size_t start = i_;
      while (i_ < s_.size() && (hex ? std::isxdigit(static_cast<unsigned char>(s_[i_]))
                                    : std::isdigit(static_cast<unsigned char>(s_[i_])))) {
        ++i_;
      }
      if (i_ == start) fail("a character reference without digits");
    } else {
      name();
    }
    if (i_ >= s_.size() || s_[i_] != ';') fail("an entity reference is not closed by ';'");
    ++i_;
  }
  void element() {
    std::vector<std::string> open;
    for (;;) {
      // At '<' of a start or end tag.
      if (starts("</")) {
        i_ += 2;
        const std::string n = name();
        skip_space();
        if (i_ >= s_.size() || s_[i_] != '>') fail("the end tag </" + n + " is not closed");
        ++i_;
        if (open.empty() || open.back() != n) {
          fail("</" + n + "> closes " +
               (open.empty() ? std::string("nothing") : "<" + open.back() + ">"));
        }
        open.pop_back();
        if (open.empty()) return;
      } else {
        ++i_;
        const std::string n = name();
        std::set<std::string> attributes;
        for (;;) {
          skip_space();
          if (i_ >= s_.size()) fail("the tag <" + n + " is not closed");
          if (s_[i_] == '>' || starts("/>")) break;
          const std::string a = name();
          if (!attributes.insert(a).second) fail("attribute " + a + " twice in <" + n + ">");
          skip_space();
          if (i_ >= s_.size() || s_[i_] != '=') fail("attribute " + a + " has no value");
          ++i_;
          skip_space();
          if (i_ >= s_.size() || (s_[i_] != '"' && s_[i_] != '\'')) {
            fail("the value of attribute " + a + " is not quoted");
          }
          const char quote = s_[i_++];
          while (i_ < s_.size() && s_[i_] != quote) {
            if (s_[i_] == '<') fail("'<' in the value of attribute " + a);
            if (s_[i_] == '&') {
              reference();
            } else {
              ++i_;
            }
          }
          if (i_ >= s_.size()) fail("the value of attribute " + a + " is not closed");
          ++i_;
        }
        if (starts("/>")) {
          i_ += 2;
          if (open.empty()) return;
        } else {
          ++i_;
          open.push_back(n);
        }
      }
      // Content up to the next tag.
      for (;;) {
        if (i_ >= s_.size()) fail("<" + open.back() + "> is not closed");
        if (starts("<!--")) {
          comment();
        } else if (starts("<![CDATA[")) {
          skip_past("]]>", "a CDATA section is not closed");
        } else if (starts("<?")) {
          skip_past("?>", "a processing instruction is not closed");
        } else if (s_[i_] == '<') {
          break;
        } else if (s_[i_] == '&') {
          reference();
        } else {
          ++i_;
        }
      }
    }
  }

  std::string file_;
  std::string s_;
  std::size_t i_ = 0;
};

}  // namespace

void check_xml_file(const std::string& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw ConfigError(file + ": cannot open the file");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (text.size() > (1u << 22))
    throw ConfigError(file + ": more than 4 MiB: not a QoS profiles file");
  if (text.find(std::string(1, 0)) != std::string::npos)
    throw ConfigError(file + ": not a text file");
  XmlChecker(file, std::move(text)).run();
}

}  // namespace pgpc
