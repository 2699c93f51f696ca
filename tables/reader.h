// Reading one JSON object of a user's file (a world spec, a QA rules file):
// every problem is collected with its JSON path ("<source>: <path>: expected
// ..., got ..."), unknown keys included, with a did-you-mean. Used by the key
// tables (tables/fields.h) and the readers built on them.
#pragma once
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "exporters/json_input.h"
#include "mesh/error.h"

namespace worldsmith::tables {

using nlohmann::json;

inline std::string fmt(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

inline std::string describe(const json& v) {
  std::string s;
  switch (v.type()) {
    case json::value_t::object:
      return "an object";
    case json::value_t::array:
      return "an array of " + std::to_string(v.size());
    case json::value_t::null:
      return "null";
    default:
      s = v.dump();
  }
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}

struct Ctx {
  std::string source, base_dir;
  std::vector<std::string> errors;
  std::string unknown = "unknown key";  // what a key no table lists is called ("unknown rule")
  // Paths and messages quote the spec and file names: control characters in them are shown escaped.
  void error(const std::string& path, const std::string& message) {
    errors.push_back(exporters::printable(source + ": " + path + ": " + message));
  }
  void expected(const std::string& path, const std::string& what, const json* got) {
    error(path, "expected " + what + ", got " + (got ? describe(*got) : std::string("nothing (required)")));
  }
};

// A JSON object being read: remembers the keys asked for, so that finish() can
// report unknown keys.
class Obj {
 public:
  Obj(Ctx& ctx, const json* j, std::string path) : ctx_(ctx), path_(std::move(path)) {
    if (j && j->is_object())
      j_ = j;
    else if (j)
      ctx_.expected(path_.empty() ? "/" : path_, "an object", j);
  }
  ~Obj() { finish(); }
  bool ok() const { return j_ != nullptr; }
  std::string at(const std::string& key) const { return path_ + "/" + exporters::pointer_token(key); }
  const std::string& path() const { return path_; }
  Ctx& ctx() { return ctx_; }

  const json* get(const std::string& key) {
    known_.push_back(key);
    if (!j_) return nullptr;
    auto it = j_->find(key);
    return it == j_->end() ? nullptr : &*it;
  }
  bool has(const std::string& key) { return get(key) != nullptr; }
  bool boolean(const std::string& key, bool def) {
    const json* v = get(key);
    if (!v) return def;
    if (!v->is_boolean()) {
      ctx_.expected(at(key), "true or false", v);
      return def;
    }
    return v->get<bool>();
  }

  double number(const std::string& key, double def, double lo, double hi, bool required = false) {
    const json* v = get(key);
    if (!v) {
      if (required && j_) ctx_.expected(at(key), range_text("a number", lo, hi), nullptr);
      return def;
    }
    if (!v->is_number() || !std::isfinite(v->get<double>()) || v->get<double>() < lo || v->get<double>() > hi) {
      ctx_.expected(at(key), range_text("a number", lo, hi), v);
      return def;
    }
    return v->get<double>();
  }
  std::int64_t integer(const std::string& key, std::int64_t def, std::int64_t lo, std::int64_t hi,
                       bool required = false) {
    const json* v = get(key);
    if (!v) {
      if (required && j_) ctx_.expected(at(key), range_text("an integer", double(lo), double(hi)), nullptr);
      return def;
    }
    return as_integer(*v, at(key), def, lo, hi);
  }
  std::int64_t as_integer(const json& v, const std::string& path, std::int64_t def, std::int64_t lo, std::int64_t hi) {
    bool integral =
        v.is_number_integer() || (v.is_number_float() && std::isfinite(v.get<double>()) &&
                                  std::floor(v.get<double>()) == v.get<double>() && std::fabs(v.get<double>()) < 9e15);
    if (v.is_number_unsigned() && v.get<std::uint64_t>() > std::uint64_t(INT64_MAX)) integral = false;
    std::int64_t x = !integral ? 0 : v.is_number_integer() ? v.get<std::int64_t>() : std::int64_t(v.get<double>());
    if (!integral || x < lo || x > hi) {
      ctx_.expected(path, range_text("an integer", double(lo), double(hi)), &v);
      return def;
    }
    return x;
  }
  std::string string(const std::string& key, const std::string& def, bool required = false) {
    const json* v = get(key);
    if (!v) {
      if (required && j_) ctx_.expected(at(key), "a string", nullptr);
      return def;
    }
    if (!v->is_string() || v->get<std::string>().empty()) {
      ctx_.expected(at(key), "a non-empty string", v);
      return def;
    }
    return v->get<std::string>();
  }
  template <typename E>
  E choice(const std::string& key, const std::vector<std::pair<std::string, E>>& names, E def) {
    const json* v = get(key);
    if (!v) return def;
    std::vector<std::string> words;
    for (auto& [n, e] : names) {
      if (v->is_string() && v->get<std::string>() == n) return e;
      words.push_back(n);
    }
    std::string list;
    for (std::size_t i = 0; i < words.size(); ++i) list += (i ? ", \"" : "\"") + words[i] + "\"";
    std::string hint = v->is_string() ? did_you_mean(v->get<std::string>(), words) : "";
    ctx_.expected(at(key), "one of " + list, v);
    if (!hint.empty()) ctx_.errors.back() += exporters::printable(hint);
    return def;
  }
  // [a, b] of numbers in lo..hi.
  std::array<double, 2> pair(const std::string& key, std::array<double, 2> def, double lo, double hi,
                             bool required = false) {
    const json* v = get(key);
    if (!v) {
      if (required && j_) ctx_.expected(at(key), "an array of 2 numbers", nullptr);
      return def;
    }
    if (!v->is_array() || v->size() != 2 || !(*v)[0].is_number() || !(*v)[1].is_number() ||
        !std::isfinite((*v)[0].get<double>()) || !std::isfinite((*v)[1].get<double>()) || (*v)[0].get<double>() < lo ||
        (*v)[0].get<double>() > hi || (*v)[1].get<double>() < lo || (*v)[1].get<double>() > hi) {
      ctx_.expected(at(key), "an array of 2 numbers in " + fmt(lo) + ".." + fmt(hi), v);
      return def;
    }
    return {(*v)[0].get<double>(), (*v)[1].get<double>()};
  }

  void finish() {
    if (!j_ || finished_) return;
    finished_ = true;
    for (auto& [k, v] : j_->items()) {
      if (std::find(known_.begin(), known_.end(), k) != known_.end()) continue;
      ctx_.error(at(k), ctx_.unknown + did_you_mean(k, known_));
    }
  }

 private:
  static std::string range_text(const std::string& what, double lo, double hi) {
    if (lo <= -1e300 && hi >= 1e300) return what;
    if (lo <= double(INT64_MIN) && hi >= double(INT64_MAX)) return what + " (64-bit)";
    if (hi >= 1e300 || hi >= double(INT64_MAX)) return what + " >= " + fmt(lo);
    return what + " in " + fmt(lo) + ".." + fmt(hi);
  }
  Ctx& ctx_;
  const json* j_ = nullptr;
  std::string path_;
  std::vector<std::string> known_;
  bool finished_ = false;
};

inline std::string compact(const json& v) {
  std::string s = v.dump();
  return s.size() > 60 ? s.substr(0, 57) + "..." : s;
}

// A number > 0 and at most hi.
inline double positive(Obj& o, const std::string& key, double def, double hi) {
  const json* v = o.get(key);
  if (!v) return def;
  if (!v->is_number() || !std::isfinite(v->get<double>()) || v->get<double>() <= 0.0 || v->get<double>() > hi) {
    o.ctx().expected(o.at(key), "a number > 0 and <= " + fmt(hi), v);
    return def;
  }
  return v->get<double>();
}

}  // namespace worldsmith::tables
