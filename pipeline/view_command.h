// `worldsmith view DIR`: serves a pack on 127.0.0.1 for its viewer, for
// browsers or packs that file:// does not suit.
#pragma once
#include <string>

namespace worldsmith::pipeline {

struct ViewCommand {
  std::string dir;
  int port = 0;  // 0: a free one
};

// Prints http://127.0.0.1:PORT/viewer/index.html on stdout, then serves DIR's
// regular files (GET and HEAD) until killed; 404 for anything else or outside
// DIR. A pack without viewer/ gets the binary's viewer and a pack.js made from
// its manifest.json and qa/report.json. InputError when DIR is not a pack or
// the port cannot be bound.
int run_view_command(const ViewCommand& command);

}  // namespace worldsmith::pipeline
