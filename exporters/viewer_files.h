// The offline viewer in every pack (viewer/PACKING.md): viewer/index.html with
// its scripts, three.js and its Draco decoder, and the pack's meshes and
// layer images as classic-script wrappers, so that the page opens from
// file:// without a server or network; viewer/pack.js carries the manifest
// and the QA report.
#pragma once
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "exporters/files.h"

namespace worldsmith::exporters {

// The files built into the binary: key (path under viewer/, or lib/...) and bytes.
const std::vector<std::pair<std::string_view, std::string_view>>& viewer_assets();

// Whether the viewer reads this pack file through a wrapper: the glb files and
// the landscape's layer and mask images.
bool viewer_reads(const std::string& path);

// `worldsmith_file("<key>","<base64>");` and a newline.
std::string viewer_wrapper(const std::string& key, std::string_view bytes);

// Writes viewer/: the page and its scripts, the library wrappers and a wrapper
// of every file of `files` the viewer reads (their bytes from out's root),
// those of landscape/masks/ only with `masks`.
void write_viewer(OutputDir& out, const std::vector<WrittenFile>& files, bool masks = true);

// viewer/pack.js: `worldsmith_pack(` manifest `,\n` QA report (or null) `);\n`.
std::string viewer_pack_js(std::string_view manifest_json, std::string_view qa_report_json);

}  // namespace worldsmith::exporters
