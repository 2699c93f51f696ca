// JSON from a user's file (a spec, a glTF), parsed without recursion and
// refused where nlohmann would go on silently or crash later: nesting deeper
// than a limit (its parser and DOM builder are iterative, but dump, copy and
// comparison recurse, and so does tinygltf's reader of extras), a key twice in
// one object (nlohmann keeps the last), a number beyond double range. Every
// refusal carries the line, column and JSON path where it was found.
#pragma once
#include <cstddef>
#include <cstdio>
#include <iterator>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace worldsmith::exporters {

// One reference token of a JSON Pointer (RFC 6901): "~" as "~0", "/" as "~1".
inline std::string pointer_token(std::string_view key) {
  std::string s;
  s.reserve(key.size());
  for (char c : key) {
    if (c == '~')
      s += "~0";
    else if (c == '/')
      s += "~1";
    else
      s += c;
  }
  return s;
}

// The text with control characters (C0, DEL and UTF-8 encoded C1) as \u00XX,
// so that a message quoting a file shows them instead of the terminal obeying
// them. Newlines too: one message is one line.
inline std::string printable(std::string_view text) {
  std::string s;
  s.reserve(text.size());
  char hex[8];
  for (std::size_t i = 0; i < text.size(); ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    unsigned code = 0x100;
    if (c < 0x20 || c == 0x7f)
      code = c;
    else if (c == 0xc2 && i + 1 < text.size() && static_cast<unsigned char>(text[i + 1]) >= 0x80 &&
             static_cast<unsigned char>(text[i + 1]) <= 0x9f)
      code = static_cast<unsigned char>(text[++i]);
    if (code == 0x100) {
      s += char(c);
      continue;
    }
    std::snprintf(hex, sizeof hex, "\\u%04x", code);
    s += hex;
  }
  return s;
}

struct JsonInputError : std::runtime_error {
  JsonInputError(const std::string& reason, std::size_t line, std::size_t column, std::string pointer, bool syntax)
      : std::runtime_error(reason), line(line), column(column), pointer(std::move(pointer)), syntax(syntax) {}
  std::size_t line, column;  // 1-based, of the last character read
  std::string pointer;       // JSON path of the value being read ("" at the top)
  bool syntax;               // the text is not JSON (or a number overflows), rather than JSON we refuse
};

namespace json_input_detail {

// A character iterator that remembers the last character the lexer took, so
// that the handler knows where in the text each event happens.
struct Tracked {
  using iterator_category = std::forward_iterator_tag;
  using value_type = char;
  using difference_type = std::ptrdiff_t;
  using pointer = const char*;
  using reference = const char&;
  const char* at = nullptr;
  const char** last = nullptr;
  reference operator*() const {
    *last = at;
    return *at;
  }
  Tracked& operator++() {
    ++at;
    return *this;
  }
  Tracked operator++(int) {
    Tracked t = *this;
    ++at;
    return t;
  }
  bool operator==(const Tracked& o) const { return at == o.at; }
  bool operator!=(const Tracked& o) const { return at != o.at; }
};

class Handler {
 public:
  using json = nlohmann::json;
  Handler(json& root, std::string_view text, const char* const* last, std::size_t max_depth, bool unique_keys)
      : dom_(root, true), text_(text), last_(last), max_depth_(max_depth), unique_keys_(unique_keys) {}

  bool null() { return done(dom_.null()); }
  bool boolean(bool v) { return done(dom_.boolean(v)); }
  bool number_integer(json::number_integer_t v) { return done(dom_.number_integer(v)); }
  bool number_unsigned(json::number_unsigned_t v) { return done(dom_.number_unsigned(v)); }
  bool number_float(json::number_float_t v, const json::string_t& s) { return done(dom_.number_float(v, s)); }
  bool string(json::string_t& v) { return done(dom_.string(v)); }
  bool binary(json::binary_t& v) { return done(dom_.binary(v)); }
  bool start_object(std::size_t n) {
    open(false);
    return dom_.start_object(n);
  }
  bool key(json::string_t& k) {
    Frame& f = frames_.back();
    f.key = k;
    if (unique_keys_ && !f.keys.insert(k).second)
      fail("expected each key once in an object, got \"" + k + "\" twice", false);
    return dom_.key(k);
  }
  bool end_object() {
    frames_.pop_back();
    return done(dom_.end_object());
  }
  bool start_array(std::size_t n) {
    open(true);
    return dom_.start_array(n);
  }
  bool end_array() {
    frames_.pop_back();
    return done(dom_.end_array());
  }
  template <typename Exception>
  bool parse_error(std::size_t position, const std::string&, const Exception& ex) {
    std::string what = ex.what();
    const auto syntax = what.find("syntax error");
    const auto tag = what.find("] ");
    what = syntax != std::string::npos ? what.substr(syntax) : tag != std::string::npos ? what.substr(tag + 2) : what;
    fail(what, true, position);
    return false;
  }

 private:
  struct Frame {
    bool array = false;
    std::size_t index = 0;
    std::string key;
    std::set<std::string> keys;
  };
  bool done(bool ok) {
    if (!frames_.empty() && frames_.back().array) ++frames_.back().index;
    return ok;
  }
  void open(bool array) {
    if (frames_.size() >= max_depth_)
      fail("expected JSON nested at most " + std::to_string(max_depth_) + " levels deep, got deeper", false);
    frames_.push_back({});
    frames_.back().array = array;
  }
  // Deep paths keep their first 8 and last 4 tokens: enough to find the place, short enough to read.
  std::string pointer() const {
    std::string p;
    for (std::size_t i = 0; i < frames_.size(); ++i) {
      if (frames_.size() > 16 && i == 8) p += "/...";
      if (frames_.size() > 16 && i >= 8 && i + 4 < frames_.size()) continue;
      p += '/';
      p += frames_[i].array ? std::to_string(frames_[i].index) : pointer_token(frames_[i].key);
    }
    return p;
  }
  // `position`: characters read, so the character at position - 1 (the parser's count), or the tracked one.
  [[noreturn]] void fail(const std::string& reason, bool syntax, std::size_t position = 0) const {
    if (position == 0 && *last_) position = std::size_t(*last_ - text_.data()) + 1;
    std::size_t line = 1, column = 1;
    for (std::size_t i = 0; i + 1 < position && i < text_.size(); ++i)
      text_[i] == '\n' ? (++line, column = 1) : ++column;
    throw JsonInputError(reason, line, column, pointer(), syntax);
  }

  nlohmann::detail::json_sax_dom_parser<json> dom_;
  std::string_view text_;
  const char* const* last_;
  std::size_t max_depth_;
  bool unique_keys_;
  std::vector<Frame> frames_;
};

}  // namespace json_input_detail

// Parses `text` (strictly: one value, nothing after it but whitespace) or throws JsonInputError.
inline nlohmann::json parse_json_input(std::string_view text, std::size_t max_depth, bool unique_keys = true) {
  nlohmann::json root;
  const char* last = nullptr;
  json_input_detail::Handler handler(root, text, &last, max_depth, unique_keys);
  const json_input_detail::Tracked first{text.data(), &last}, end{text.data() + text.size(), &last};
  nlohmann::json::sax_parse(first, end, &handler);
  return root;
}

}  // namespace worldsmith::exporters
