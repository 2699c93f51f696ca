#include "qa/report.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "worldsmith_version.h"

namespace worldsmith::qa {

namespace {

template <class F>
void each_check(const FileReport& f, F&& visit) {
  for (const auto& p : f.primitives)
    for (const auto& c : p.checks) visit(&p, c);
  for (const auto& c : f.file_checks) visit(static_cast<const PrimitiveReport*>(nullptr), c);
}

std::vector<const QaCheck*> with_findings(const FileReport& f, Severity s) {
  std::vector<const QaCheck*> out;
  each_check(f, [&](const PrimitiveReport*, const QaCheck& c) {
    if (!c.passed && c.severity == s) out.push_back(&c);
  });
  return out;
}

std::map<std::string, std::size_t> counts(const std::vector<const QaCheck*>& checks) {
  std::map<std::string, std::size_t> n;
  for (const auto* c : checks) n[c->name] += c->count;
  return n;
}

std::string number(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

std::string point(const Vec& p) { return "(" + number(p[0]) + ", " + number(p[1]) + ", " + number(p[2]) + ")"; }

std::string escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<')
      o += "&lt;";
    else if (c == '>')
      o += "&gt;";
    else if (c == '&')
      o += "&amp;";
    else if (c == '"')
      o += "&quot;";
    else if (c == '\'')
      o += "&#39;";
    else
      o += c;
  }
  return o;
}

// Where a primitive is: its mesh and the nodes that draw it.
std::string where(const PrimitiveReport& p) {
  std::string s = "mesh '" + p.name + "'";
  if (p.nodes.empty())
    s += " (in no scene)";
  else
    s += " at node " + p.nodes.front() +
         (p.nodes.size() > 1 ? " (+" + std::to_string(p.nodes.size() - 1) + " more nodes)" : "");
  return s;
}

std::string finding_text(const QaFinding& f) {
  std::string s;
  if (!f.elements.empty()) {
    s += "[";
    for (std::size_t k = 0; k < f.elements.size(); ++k) s += (k ? "," : "") + std::to_string(f.elements[k]);
    s += "]";
  }
  if (f.position) s += (s.empty() ? "at " : " at ") + point(*f.position);
  if (f.to) s += " to " + point(*f.to);
  if (f.value) s += (s.empty() ? "value " : " value ") + number(*f.value);
  return s;
}

}  // namespace

bool FileReport::passed() const { return readable() && failed().empty(); }
std::vector<const QaCheck*> FileReport::failed() const { return with_findings(*this, Severity::error); }
std::vector<const QaCheck*> FileReport::warnings() const { return with_findings(*this, Severity::warning); }

std::string qa_table(const std::vector<FileReport>& files) {
  std::string out;
  std::size_t failed = 0, unreadable = 0, warned = 0;
  for (const auto& f : files) {
    const auto errors = f.failed(), warnings = f.warnings();
    const char* verdict = !f.readable() ? "UNREADABLE" : !errors.empty() ? "FAIL" : !warnings.empty() ? "WARN" : "PASS";
    failed += f.readable() && !errors.empty(), unreadable += !f.readable(),
        warned += f.readable() && errors.empty() && !warnings.empty();
    char line[160];
    std::snprintf(line, sizeof line, "%-10s %5zu primitives %10zu triangles  ", verdict, f.primitives.size(),
                  f.triangles);
    out += line + f.path + "\n";
    if (!f.readable()) {
      out += "    " + f.unreadable + "\n";
      continue;
    }
    // Each failing primitive with its first error and where it is.
    std::size_t shown = 0, more = 0;
    each_check(f, [&](const PrimitiveReport* p, const QaCheck& c) {
      if (!c.fails()) return;
      if (shown == 8) return void(++more);
      ++shown;
      out += "    error " + c.name + " in " + (p ? where(*p) : "the file") + ": " + c.summary;
      if (c.worst)
        out += "; worst " + finding_text(*c.worst);
      else if (!c.findings.empty() && !finding_text(c.findings.front()).empty())
        out += "; first " + finding_text(c.findings.front());
      out += "\n";
    });
    if (more) out += "    ... and " + std::to_string(more) + " more failing checks\n";
    if (!warnings.empty()) {
      std::string w;
      for (const auto& [name, n] : counts(warnings))
        w += (w.empty() ? "" : ", ") + name + " (" + std::to_string(n) + ")";
      out += "    warnings: " + w + "\n";
    }
  }
  out += std::to_string(files.size()) + " files: " + std::to_string(files.size() - failed - unreadable) + " passed (" +
         std::to_string(warned) + " with warnings), " + std::to_string(failed) + " failed, " +
         std::to_string(unreadable) + " unreadable\n";
  return out;
}

namespace {

constexpr std::size_t kJsonFindings = 20, kHtmlFindings = 10;

nlohmann::json finding_json(const QaFinding& f) {
  nlohmann::json j = {{"elements", f.elements}};
  if (f.position) j["position"] = *f.position;
  if (f.to) j["to"] = *f.to;
  if (f.value) j["value"] = *f.value;
  return j;
}

nlohmann::json check_json(const QaCheck& c) {
  nlohmann::json j = {{"name", c.name},
                      {"severity", severity_name(c.severity)},
                      {"passed", c.passed},
                      {"count", c.count},
                      {"summary", c.summary}};
  if (c.passed) return j;
  j["findings"] = nlohmann::json::array();
  for (std::size_t k = 0; k < c.findings.size() && k < kJsonFindings; ++k)
    j["findings"].push_back(finding_json(c.findings[k]));
  if (c.worst) j["worst"] = finding_json(*c.worst);
  return j;
}

nlohmann::json checks_json(const std::vector<QaCheck>& checks) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& c : checks) a.push_back(check_json(c));
  return a;
}

}  // namespace

std::string qa_json(const std::vector<FileReport>& files) {
  nlohmann::json j;
  j["report"] = "worldsmith-qa/2";
  j["generator"] = std::string("worldsmith ") + WORLDSMITH_VERSION;
  j["files"] = nlohmann::json::array();
  std::size_t passed = 0, unreadable = 0, triangles = 0;
  for (const auto& f : files) {
    nlohmann::json jf = {
        {"path", f.path}, {"readable", f.readable()}, {"passed", f.passed()}, {"triangles", f.triangles}};
    passed += f.passed(), unreadable += !f.readable(), triangles += f.triangles;
    if (!f.readable()) jf["reason"] = f.unreadable;
    jf["errors"] = counts(f.failed());
    jf["warnings"] = counts(f.warnings());
    jf["primitives"] = nlohmann::json::array();
    for (const auto& p : f.primitives) {
      nlohmann::json jp = {{"name", p.name}, {"mesh", p.mesh},         {"index", p.index},        {"nodes", p.nodes},
                           {"mode", p.mode}, {"vertices", p.vertices}, {"triangles", p.triangles}};
      jp["checks"] = checks_json(p.checks);
      jf["primitives"].push_back(std::move(jp));
    }
    jf["file_checks"] = checks_json(f.file_checks);
    if (f.readable() && f.lo[0] <= f.hi[0]) jf["bounds"] = {{"min", f.lo}, {"max", f.hi}};
    j["files"].push_back(std::move(jf));
  }
  j["summary"] = {{"files", files.size()},
                  {"passed", passed},
                  {"failed", files.size() - passed - unreadable},
                  {"unreadable", unreadable},
                  {"triangles", triangles}};
  j["passed"] = passed == files.size();
  return j.dump() + "\n";
}

namespace {

const char* colour(Severity s) {
  return s == Severity::error ? "#c0392b" : s == Severity::warning ? "#d68910" : "#7f8c8d";
}

// Top, front and side views of the file's box, a sample of its vertices in
// grey for its shape, and its findings: glTF axes,
// top looks down -y (x right, z down), front along -z (x right, y up), side
// along -x (-z right, y up).
std::string views(const FileReport& f) {
  if (f.lo[0] > f.hi[0]) return "";  // no finite position to draw
  struct View {
    const char* name;
    int u, v;
    double su, sv;
  };
  static const View kViews[] = {{"top", 0, 2, 1, 1}, {"front", 0, 1, 1, -1}, {"side", 2, 1, -1, -1}};
  std::string svg;
  for (const auto& view : kViews) {
    auto axis = [&](int a, double s) {
      return std::pair{s > 0 ? f.lo[std::size_t(a)] : -f.hi[std::size_t(a)],
                       s > 0 ? f.hi[std::size_t(a)] : -f.lo[std::size_t(a)]};
    };
    const auto [u0, u1] = axis(view.u, view.su);
    const auto [v0, v1] = axis(view.v, view.sv);
    const double w = std::max(u1 - u0, 1e-9), h = std::max(v1 - v0, 1e-9), scale = 150.0 / std::max(w, h);
    auto X = [&](const Vec& p) { return number(8 + (view.su * p[std::size_t(view.u)] - u0) * scale); };
    auto Y = [&](const Vec& p) { return number(8 + (view.sv * p[std::size_t(view.v)] - v0) * scale); };
    svg += "<figure><svg xmlns='http://www.w3.org/2000/svg' width='" + number(w * scale + 16) + "' height='" +
           number(h * scale + 16) + "'><rect x='8' y='8' width='" + number(w * scale) + "' height='" +
           number(h * scale) + "' fill='#f4f6f0' stroke='#888'/>";
    for (const auto& p : f.sample) svg += "<circle cx='" + X(p) + "' cy='" + Y(p) + "' r='1' fill='#9aa39a'/>";
    std::size_t drawn = 0;
    each_check(f, [&](const PrimitiveReport*, const QaCheck& c) {
      if (c.passed || c.severity == Severity::info) return;
      for (std::size_t k = 0; k < c.findings.size() && k < kHtmlFindings && drawn < 400; ++k) {
        const auto& p = c.findings[k];
        if (!p.position) continue;
        ++drawn;
        const std::string title = "<title>" + escape(c.name + " " + finding_text(p)) + "</title>";
        if (p.to)
          svg += "<line x1='" + X(*p.position) + "' y1='" + Y(*p.position) + "' x2='" + X(*p.to) + "' y2='" + Y(*p.to) +
                 "' stroke='" + colour(c.severity) + "' stroke-width='2'>" + title + "</line>";
        svg += "<circle cx='" + X(*p.position) + "' cy='" + Y(*p.position) + "' r='2.5' fill='" + colour(c.severity) +
               "'>" + title + "</circle>";
      }
    });
    svg += std::string("</svg><figcaption>") + view.name + "</figcaption></figure>";
  }
  return "<div class='views'>" + svg + "</div>";
}

}  // namespace

std::string qa_html(const std::vector<FileReport>& files, const std::string& viewer) {
  std::string h =
      "<!doctype html><html><head><meta charset='utf-8'><title>worldsmith QA</title><style>"
      "body{font:14px sans-serif;margin:2em;max-width:70em}td,th{padding:2px 8px;text-align:left;vertical-align:top}"
      ".pass{color:#1a7f37}.fail,.error{color:#c0392b}.warning{color:#b9770e}.info{color:#7f8c8d}"
      "section{border-top:1px solid "
      "#ccc;margin-top:1.5em}code{font-size:12px}.views{display:flex;gap:1em}figure{margin:0}"
      "figcaption{font-size:11px;color:#666;text-align:center}</style></head><body><h1>worldsmith QA</h1>";
  std::size_t passed = 0, unreadable = 0;
  for (const auto& f : files) passed += f.passed(), unreadable += !f.readable();
  h += "<p>" + std::to_string(files.size()) + " files: <span class='pass'>" + std::to_string(passed) +
       " passed</span>, <span class='fail'>" + std::to_string(files.size() - passed - unreadable) + " failed</span>, " +
       std::to_string(unreadable) + " unreadable. Only errors fail a file.</p>";

  // By check: how many files and findings.
  struct Tally {
    Severity severity;
    std::size_t files = 0, findings = 0;
    std::vector<std::string> paths;
  };
  std::map<std::string, Tally> by_check;
  for (const auto& f : files) {
    std::map<std::string, std::pair<Severity, std::size_t>> here;
    each_check(f, [&](const PrimitiveReport*, const QaCheck& c) {
      if (c.passed || c.severity == Severity::info) return;
      auto& e = here[c.name];
      e.first = c.severity, e.second += c.count;
    });
    for (const auto& [name, e] : here) {
      auto& t = by_check.try_emplace(name, Tally{e.first, 0, 0, {}}).first->second;
      ++t.files, t.findings += e.second;
      if (t.paths.size() < 5) t.paths.push_back(f.path);
    }
  }
  h += "<h2>By check</h2><table><tr><th>check</th><th>severity</th><th>files</th><th>findings</th><th>first "
       "files</th></tr>";
  for (const auto& [name, t] : by_check) {
    h += "<tr><td>" + escape(name) + "</td><td class='" + severity_name(t.severity) + "'>" + severity_name(t.severity) +
         "</td><td>" + std::to_string(t.files) + "</td><td>" + std::to_string(t.findings) + "</td><td>";
    for (const auto& p : t.paths) h += "<a href='#" + escape(p) + "'>" + escape(p) + "</a> ";
    h += "</td></tr>";
  }
  if (by_check.empty()) h += "<tr><td colspan='5'>no errors or warnings</td></tr>";
  h += "</table>";

  h += "<h2>By "
       "asset</h2><table><tr><th>file</th><th>result</th><th>primitives</th><th>triangles</th><th>errors</"
       "th><th>warnings</th></tr>";
  for (const auto& f : files) {
    std::string e, w;
    for (const auto& [name, n] : counts(f.failed())) e += escape(name) + " (" + std::to_string(n) + ") ";
    for (const auto& [name, n] : counts(f.warnings())) w += escape(name) + " (" + std::to_string(n) + ") ";
    const bool detail = !f.readable() || !e.empty() || !w.empty();
    h += "<tr><td>" + (detail ? "<a href='#" + escape(f.path) + "'>" + escape(f.path) + "</a>" : escape(f.path)) +
         "</td><td class='" +
         (f.passed()     ? "pass'>pass"
          : f.readable() ? "fail'>FAIL"
                         : "fail'>unreadable") +
         "</td><td>" + std::to_string(f.primitives.size()) + "</td><td>" + std::to_string(f.triangles) + "</td><td>" +
         e + "</td><td>" + w + "</td></tr>";
  }
  h += "</table>";

  for (const auto& f : files) {
    if (f.readable() && f.failed().empty() && f.warnings().empty()) continue;
    h += "<section id='" + escape(f.path) + "'><h3>" + escape(f.path) + " <span class='" +
         (f.passed()     ? "pass'>pass"
          : f.readable() ? "fail'>FAIL"
                         : "fail'>unreadable") +
         "</span></h3>";
    if (!f.readable()) {
      h += "<p class='fail'>" + escape(f.unreadable) + "</p></section>";
      continue;
    }
    h += views(f) + "<ul>";
    each_check(f, [&](const PrimitiveReport* p, const QaCheck& c) {
      if (c.passed || c.severity == Severity::info) return;
      h += std::string("<li><b class='") + severity_name(c.severity) + "'>" + severity_name(c.severity) + " " +
           escape(c.name) + "</b> in " + escape(p ? where(*p) : "the file") + ": " + escape(c.summary) + "<br><code>";
      for (std::size_t k = 0; k < c.findings.size() && k < kHtmlFindings; ++k) {
        const QaFinding& fk = c.findings[k];
        h += escape(finding_text(fk));
        if (!viewer.empty() && fk.position) {  // glTF axes: world X, Y north = -z, height = y
          const auto& q = *fk.position;
          h += " <a href='" + escape(viewer) + "#x=" + number(q[0]) + "&amp;y=" + number(-q[2]) +
               "&amp;z=" + number(q[1]) + "&amp;dist=80&amp;el=45'>view</a>";
        }
        h += "<br>";
      }
      if (c.count > std::min(c.findings.size(), kHtmlFindings))
        h += "and " + std::to_string(c.count - std::min(c.findings.size(), kHtmlFindings)) + " more";
      h += "</code></li>";
    });
    h += "</ul></section>";
  }
  return h + "</body></html>\n";
}

std::string qa_junit(const std::vector<FileReport>& files) {
  std::size_t failures = 0, errors = 0;
  for (const auto& f : files) failures += f.readable() && !f.passed(), errors += !f.readable();
  std::string x = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites name=\"worldsmith qa\" tests=\"" +
                  std::to_string(files.size()) + "\" failures=\"" + std::to_string(failures) + "\" errors=\"" +
                  std::to_string(errors) + "\">\n<testsuite name=\"worldsmith qa\" tests=\"" +
                  std::to_string(files.size()) + "\" failures=\"" + std::to_string(failures) + "\" errors=\"" +
                  std::to_string(errors) + "\">\n";
  for (const auto& f : files) {
    const auto slash = f.path.find_last_of('/');
    const std::string dir = slash == std::string::npos ? "." : f.path.substr(0, slash), file = f.path.substr(slash + 1);
    x += "  <testcase classname=\"" + escape(dir) + "\" name=\"" + escape(file) + "\">\n";
    if (!f.readable()) {
      x += "    <error message=\"unreadable\">" + escape(f.unreadable) + "</error>\n";
    } else {
      std::string fail, out;
      each_check(f, [&](const PrimitiveReport* p, const QaCheck& c) {
        if (c.passed || c.severity == Severity::info) return;
        std::string line = std::string(severity_name(c.severity)) + " " + c.name + " in " +
                           (p ? where(*p) : "the file") + ": " + c.summary;
        if (c.worst)
          line += "; worst " + finding_text(*c.worst);
        else if (!c.findings.empty())
          line += "; first " + finding_text(c.findings.front());
        (c.severity == Severity::error ? fail : out) += line + "\n";
      });
      if (!fail.empty()) {
        const auto first = fail.substr(0, fail.find('\n'));
        x += "    <failure message=\"" + escape(first.substr(0, 200)) + "\">" + escape(fail) + "</failure>\n";
      }
      if (!out.empty()) x += "    <system-out>" + escape(out) + "</system-out>\n";
    }
    x += "  </testcase>\n";
  }
  return x + "</testsuite>\n</testsuites>\n";
}

}  // namespace worldsmith::qa
