#include "exporters/viewer_files.h"

#include <openssl/evp.h>

#include <regex>

namespace worldsmith::exporters {

bool viewer_reads(const std::string& path) {
  static const std::regex layer(R"(^landscape/(layers|masks)/[^/]+\.png$)");
  return (path.size() > 4 && path.compare(path.size() - 4, 4, ".glb") == 0) || std::regex_match(path, layer);
}

std::string viewer_wrapper(const std::string& key, std::string_view bytes) {
  std::string b64(4 * ((bytes.size() + 2) / 3), '\0');
  const int n = EVP_EncodeBlock(reinterpret_cast<unsigned char*>(b64.data()),
                                reinterpret_cast<const unsigned char*>(bytes.data()), int(bytes.size()));
  b64.resize(std::size_t(n));
  std::string quoted;
  for (char c : key) {
    if (c == '"' || c == '\\') quoted += '\\';
    quoted += c;
  }
  return "worldsmith_file(\"" + quoted + "\",\"" + b64 + "\");\n";
}

void write_viewer(OutputDir& out, const std::vector<WrittenFile>& files, bool masks) {
  for (const auto& [key, bytes] : viewer_assets()) {
    const std::string k(key);
    if (k.rfind("lib/", 0) != 0 || k == "lib/LICENSE-three.txt")  // the page, its scripts, the licence
      out.write("viewer/" + k, std::string(bytes));
    else
      out.write("viewer/data/" + k + ".js", viewer_wrapper(k, bytes));
  }
  for (const auto& f : files)
    if (viewer_reads(f.path) && (masks || f.path.rfind("landscape/masks/", 0) != 0))
      out.write("viewer/data/" + f.path + ".js", viewer_wrapper(f.path, read_file_bytes(out.root() + "/" + f.path)));
}

std::string viewer_pack_js(std::string_view manifest_json, std::string_view qa_report_json) {
  std::string s = "worldsmith_pack(";
  s += manifest_json;
  s += ",\n";
  s += qa_report_json.empty() ? std::string_view("null") : qa_report_json;
  s += ");\n";
  return s;
}

}  // namespace worldsmith::exporters
