#include "exporters/qa_report.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <map>

#include "worldsmith_version.h"

namespace worldsmith::exporters {

bool QaFileReport::passed() const { return failed().empty(); }

std::vector<const mesh::QaCheck*> QaFileReport::failed() const {
  std::vector<const mesh::QaCheck*> out;
  for (const auto& p : primitives)
    for (const auto& c : p.checks)
      if (!c.passed) out.push_back(&c);
  for (const auto& c : set_checks)
    if (!c.passed) out.push_back(&c);
  return out;
}

namespace {

std::map<std::string, std::size_t> failures_by_check(const QaFileReport& f) {
  std::map<std::string, std::size_t> n;
  for (const auto* c : f.failed()) n[c->name] += c->count;
  return n;
}

nlohmann::json check_json(const mesh::QaCheck& c) {
  nlohmann::json j = {{"name", c.name}, {"passed", c.passed}, {"count", c.count}, {"summary", c.summary}};
  j["findings"] = nlohmann::json::array();
  for (const auto& f : c.findings) j["findings"].push_back({{"elements", f.elements}, {"position", f.position}});
  return j;
}

std::string escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<') o += "&lt;";
    else if (c == '>') o += "&gt;";
    else if (c == '&') o += "&amp;";
    else if (c == '"') o += "&quot;";
    else o += c;
  }
  return o;
}

std::string number(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3f", v);
  return b;
}

// A top-down picture (glTF x right, z down: north up) of the file's ground box
// with a dot per finding that has a position.
std::string picture(const QaFileReport& f) {
  const double x0 = f.ground_box[0], z0 = f.ground_box[1], x1 = f.ground_box[2], z1 = f.ground_box[3];
  const double w = std::max(x1 - x0, 1e-9), h = std::max(z1 - z0, 1e-9);
  const double scale = 240.0 / std::max(w, h);
  std::string svg = "<svg xmlns='http://www.w3.org/2000/svg' width='" + number(w * scale + 20) + "' height='" + number(h * scale + 20) +
                    "'><rect x='10' y='10' width='" + number(w * scale) + "' height='" + number(h * scale) +
                    "' fill='#eef2e6' stroke='#666'/>";
  for (const auto* c : f.failed())
    for (const auto& p : c->findings) {
      if (p.position == std::array<double, 3>{}) continue;
      svg += "<circle cx='" + number(10 + (p.position[0] - x0) * scale) + "' cy='" + number(10 + (p.position[2] - z0) * scale) +
             "' r='3' fill='#d03030'><title>" + escape(c->name) + " at " + number(p.position[0]) + ", " + number(p.position[1]) + ", " +
             number(p.position[2]) + "</title></circle>";
    }
  return svg + "</svg>";
}

}  // namespace

std::string qa_table(const std::vector<QaFileReport>& files) {
  std::string out;
  for (const auto& f : files) {
    std::string failed;
    for (const auto& [name, n] : failures_by_check(f)) failed += (failed.empty() ? "" : ", ") + name + " (" + std::to_string(n) + ")";
    char line[160];
    std::snprintf(line, sizeof line, "%s  %6zu primitives %10zu triangles  ", f.passed() ? "PASS" : "FAIL", f.primitives.size(), f.triangles);
    out += line + f.path + (failed.empty() ? "" : "\n      failed: " + failed) + "\n";
  }
  std::size_t bad = 0;
  for (const auto& f : files) bad += !f.passed();
  out += std::to_string(files.size()) + " files, " + std::to_string(bad) + " failed\n";
  return out;
}

std::string qa_json(const std::vector<QaFileReport>& files) {
  nlohmann::json j;
  j["generator"] = std::string("worldsmith ") + WORLDSMITH_VERSION;
  j["files"] = nlohmann::json::array();
  bool all = true;
  for (const auto& f : files) {
    nlohmann::json jf = {{"path", f.path}, {"passed", f.passed()}, {"triangles", f.triangles}};
    jf["failed_checks"] = failures_by_check(f);
    jf["primitives"] = nlohmann::json::array();
    for (const auto& p : f.primitives) {
      nlohmann::json jp = {{"name", p.name}, {"vertices", p.vertices}, {"triangles", p.triangles}};
      jp["checks"] = nlohmann::json::array();
      for (const auto& c : p.checks) jp["checks"].push_back(check_json(c));
      jf["primitives"].push_back(jp);
    }
    jf["set_checks"] = nlohmann::json::array();
    for (const auto& c : f.set_checks) jf["set_checks"].push_back(check_json(c));
    j["files"].push_back(jf);
    all = all && f.passed();
  }
  j["passed"] = all;
  return j.dump(2) + "\n";
}

std::string qa_html(const std::vector<QaFileReport>& files) {
  std::string h = "<!doctype html><html><head><meta charset='utf-8'><title>worldsmith QA</title><style>"
                  "body{font:14px sans-serif;margin:2em}td,th{padding:2px 8px;text-align:left}.pass{color:#1a7f37}.fail{color:#c0392b}"
                  "section{border-top:1px solid #ccc;margin-top:1.5em}code{font-size:12px}</style></head><body><h1>worldsmith QA</h1>"
                  "<table><tr><th>file</th><th>result</th><th>primitives</th><th>triangles</th><th>failed checks</th></tr>";
  for (const auto& f : files) {
    std::string failed;
    for (const auto& [name, n] : failures_by_check(f)) failed += escape(name) + " (" + std::to_string(n) + ") ";
    h += "<tr><td><a href='#" + escape(f.path) + "'>" + escape(f.path) + "</a></td><td class='" + (f.passed() ? "pass'>pass" : "fail'>FAIL") +
         "</td><td>" + std::to_string(f.primitives.size()) + "</td><td>" + std::to_string(f.triangles) + "</td><td>" + failed + "</td></tr>";
  }
  h += "</table>";
  for (const auto& f : files) {
    h += "<section id='" + escape(f.path) + "'><h2>" + escape(f.path) + " <span class='" + (f.passed() ? "pass'>pass" : "fail'>FAIL") + "</span></h2>";
    for (const auto& c : f.set_checks) h += "<p>" + escape(c.name) + ": " + escape(c.summary) + "</p>";
    if (!f.passed()) {
      h += picture(f) + "<ul>";
      auto list = [&](const std::string& where, const mesh::QaCheck& c) {
        if (c.passed) return;
        h += "<li><b>" + escape(c.name) + "</b> in " + escape(where) + ": " + escape(c.summary) + "<br><code>";
        for (const auto& p : c.findings) {
          std::string ids;
          for (auto e : p.elements) ids += (ids.empty() ? "" : ",") + std::to_string(e);
          h += "[" + ids + "] at (" + number(p.position[0]) + ", " + number(p.position[1]) + ", " + number(p.position[2]) + ") ";
        }
        h += "</code></li>";
      };
      for (const auto& p : f.primitives)
        for (const auto& c : p.checks) list(p.name, c);
      for (const auto& c : f.set_checks) list("the file's primitives together", c);
      h += "</ul>";
    }
    h += "</section>";
  }
  return h + "</body></html>\n";
}

}  // namespace worldsmith::exporters
