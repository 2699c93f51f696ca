#include "tables/generate.h"

#include <cmath>
#include <stdexcept>

namespace worldsmith::tables {

using nlohmann::ordered_json;

std::string doc_number(double v) {
  const double a = std::fabs(v);
  if ((a >= 1e5 && a < 1e300) || (a > 0 && a < 1e-4)) {
    const double e = std::round(std::log10(a));
    if (std::pow(10.0, e) == a) return (v < 0 ? "-1e" : "1e") + std::to_string(int(e));
  }
  return fmt(v);
}

ordered_json json_number(double v) {
  if (std::floor(v) == v && std::fabs(v) < 9e15) return std::int64_t(v);
  return v;
}

std::string plain_text(std::string s) {
  std::erase(s, '`');
  for (std::size_t k = s.find("\\|"); k != std::string::npos; k = s.find("\\|", k)) s.erase(k, 1);
  return s;
}

std::string replace_marked(const std::string& text, const std::string& name, const std::string& table,
                           const std::string& file) {
  const std::string begin = "<!-- fields: " + name + " -->\n", end = "<!-- end fields -->";
  const auto a = text.find(begin);
  if (a == std::string::npos)
    throw std::runtime_error(file + ": no \"" + begin.substr(0, begin.size() - 1) + "\" marker");
  const auto b = text.find(end, a);
  if (b == std::string::npos) throw std::runtime_error(file + ": \"" + name + "\" has no end marker");
  std::string out = text;
  out.replace(a + begin.size(), b - a - begin.size(), table);
  return out;
}

}  // namespace worldsmith::tables
