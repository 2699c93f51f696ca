#include "pipeline/view_command.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <optional>

#include "exporters/files.h"
#include "exporters/viewer_files.h"
#include "mesh/error.h"

namespace worldsmith::pipeline {

namespace {

namespace fs = std::filesystem;

std::string content_type(const std::string& path) {
  static const std::map<std::string, std::string> types = {
      {".html", "text/html; charset=utf-8"}, {".js", "text/javascript"}, {".css", "text/css"},
      {".json", "application/json"},         {".png", "image/png"},      {".glb", "model/gltf-binary"},
      {".wasm", "application/wasm"},         {".csv", "text/csv"},       {".txt", "text/plain"}};
  const auto it = types.find(fs::path(path).extension().string());
  return it != types.end() ? it->second : "application/octet-stream";
}

std::optional<std::string> percent_decoded(const std::string& s) {
  std::string out;
  for (std::size_t k = 0; k < s.size(); ++k) {
    if (s[k] != '%') {
      out += s[k];
      continue;
    }
    if (k + 2 >= s.size() || !std::isxdigit(static_cast<unsigned char>(s[k + 1])) ||
        !std::isxdigit(static_cast<unsigned char>(s[k + 2])))
      return std::nullopt;
    out += char(std::stoi(s.substr(k + 1, 2), nullptr, 16));
    k += 2;
  }
  return out;
}

// The bytes for a request path, or none (404).
std::optional<std::string> lookup(const fs::path& root, const std::string& target, bool own_viewer) {
  const auto decoded = percent_decoded(target.substr(0, target.find_first_of("?#")));
  if (!decoded || decoded->empty() || (*decoded)[0] != '/' || decoded->find('\0') != std::string::npos)
    return std::nullopt;
  const std::string rel = decoded->substr(1);
  if (!own_viewer && rel.rfind("viewer/", 0) == 0) {  // the binary's viewer for an older pack
    const std::string key = rel.substr(7);
    if (key == "pack.js") {
      const std::string manifest = exporters::read_file_bytes((root / "manifest.json").string());
      std::string qa;
      if (fs::is_regular_file(root / "qa/report.json"))
        qa = exporters::read_file_bytes((root / "qa/report.json").string());
      return exporters::viewer_pack_js(manifest, qa);
    }
    for (const auto& [k, bytes] : exporters::viewer_assets()) {
      if (key == k) return std::string(bytes);
      if (key == "data/" + std::string(k) + ".js" && k.substr(0, 4) == "lib/")
        return exporters::viewer_wrapper(std::string(k), bytes);
    }
    return std::nullopt;
  }
  std::error_code ec;
  const fs::path file = fs::weakly_canonical(root / rel, ec);
  if (ec) return std::nullopt;
  const auto [end, _] = std::mismatch(root.begin(), root.end(), file.begin(), file.end());
  if (end != root.end() || !fs::is_regular_file(file, ec)) return std::nullopt;  // outside DIR, or not a file
  try {
    return exporters::read_file_bytes(file.string());
  } catch (const InputError&) {
    return std::nullopt;
  }
}

void send_all(int fd, const std::string& s) {
  for (std::size_t sent = 0; sent < s.size();) {
    const ssize_t n = ::send(fd, s.data() + sent, s.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) return;
    sent += std::size_t(n);
  }
}

void serve(int client, const fs::path& root, bool own_viewer) {
  std::string request;
  char buf[4096];
  while (request.find("\r\n\r\n") == std::string::npos && request.size() < 65536) {
    const ssize_t n = ::recv(client, buf, sizeof buf, 0);
    if (n <= 0) return;
    request.append(buf, std::size_t(n));
  }
  const std::size_t a = request.find(' '), b = a == std::string::npos ? a : request.find(' ', a + 1);
  if (b == std::string::npos)
    return send_all(client, "HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\nConnection: close\r\n\r\n");
  const std::string method = request.substr(0, a), target = request.substr(a + 1, b - a - 1);
  if (method != "GET" && method != "HEAD")
    return send_all(
        client,
        "HTTP/1.1 405 Method Not Allowed\r\nAllow: GET, HEAD\r\nContent-Length: 0\r\nConnection: close\r\n\r\n");
  const auto body = lookup(root, target, own_viewer);
  if (!body) return send_all(client, "HTTP/1.1 404 Not Found\r\nContent-Length: 0\r\nConnection: close\r\n\r\n");
  send_all(client, "HTTP/1.1 200 OK\r\nContent-Type: " + content_type(target.substr(0, target.find_first_of("?#"))) +
                       "\r\nContent-Length: " + std::to_string(body->size()) +
                       "\r\nCache-Control: no-store\r\nConnection: close\r\n\r\n");
  if (method == "GET") send_all(client, *body);
}

}  // namespace

int run_view_command(const ViewCommand& c) {
  std::error_code ec;
  const fs::path root = fs::canonical(c.dir, ec);
  if (ec || !fs::is_regular_file(root / "manifest.json"))
    throw InputError(c.dir + ": not a pack (no manifest.json); build one with `worldsmith build -o " + c.dir + "`");
  const bool own_viewer = fs::is_regular_file(root / "viewer/index.html");
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  const int one = 1;
  ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = htons(std::uint16_t(c.port));
  if (fd < 0 || ::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 || ::listen(fd, 64) != 0)
    throw InputError("--port " + std::to_string(c.port) + ": cannot listen on 127.0.0.1 (" + std::strerror(errno) +
                     ")");
  socklen_t len = sizeof addr;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &len);
  std::printf("http://127.0.0.1:%d/viewer/index.html\n", int(ntohs(addr.sin_port)));
  std::fflush(stdout);
  for (;;) {
    const int client = ::accept(fd, nullptr, nullptr);
    if (client < 0) {
      if (errno == EINTR) continue;
      break;
    }
    serve(client, root, own_viewer);
    ::close(client);
  }
  ::close(fd);
  return 1;
}

}  // namespace worldsmith::pipeline
