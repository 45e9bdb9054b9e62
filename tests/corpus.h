// The meshes the suites run over: the in-repository corpus (tests/data, redistributable files
// only; tests/data/README.md lists each one's source and licence) and, when the folder named by
// UNFOLD_MESH_DIR exists, the larger optional corpus (by default ../shared/meshes beside the
// checkout). Both have the same sub-folders: disk/ closed/ boundary_multi/ multi_component/
// quad/ bad/ gltf/ voxel/. A file in both is taken once, from tests/data.
#pragma once

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

namespace unfold::corpus {

namespace fs = std::filesystem;

inline const fs::path& in_repo_root() {
  static const fs::path root = fs::path(UNFOLD_SOURCE_DIR) / "tests" / "data";
  return root;
}

// True when the optional corpus is there; says once per process when it is not.
inline bool optional_present() {
  static const bool present = [] {
    std::error_code ec;
    const bool there = fs::is_directory(fs::path(UNFOLD_MESH_DIR), ec);
    if (!there)
      std::fprintf(stderr,
                   "note: the optional corpus UNFOLD_MESH_DIR=%s is absent: running on tests/data only\n",
                   UNFOLD_MESH_DIR);
    return there;
  }();
  return present;
}

// tests/data first, then UNFOLD_MESH_DIR when present.
inline std::vector<fs::path> roots() {
  std::vector<fs::path> r = {in_repo_root()};
  if (optional_present()) r.push_back(fs::path(UNFOLD_MESH_DIR));
  return r;
}

// `rel` (e.g. "disk/face.obj") in the first corpus that has it; the tests/data path when none
// has it (so that a test opening it fails naming the in-repository place).
inline fs::path path(const std::string& rel) {
  std::error_code ec;
  for (const fs::path& root : roots())
    if (fs::exists(root / rel, ec)) return root / rel;
  return in_repo_root() / rel;
}

// True when `rel` is in tests/data (a test that must run on a clone alone checks this).
inline bool in_repo(const std::string& rel) {
  std::error_code ec;
  return fs::exists(in_repo_root() / rel, ec);
}

// True when a test may count on `rel`: it is in tests/data, or the optional corpus (which holds
// every file the tests name) is there. A case on an optional-only file is skipped otherwise.
inline bool expected(const std::string& rel) { return in_repo(rel) || optional_present(); }

inline std::string lower_extension(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext;
}

// The regular files of `folder` in every corpus, as names relative to `folder` ("face.obj";
// "Box/glTF-Binary/Box.glb" when `recursive`), sorted, each once. `extensions` (lower case, with
// the dot) filters; empty takes every file.
inline std::vector<std::string> files(const std::string& folder, const std::vector<std::string>& extensions = {},
                                      bool recursive = false) {
  std::vector<std::string> out;
  auto take = [&](const fs::path& dir, const fs::directory_entry& e) {
    if (!e.is_regular_file()) return;
    if (!extensions.empty() &&
        std::find(extensions.begin(), extensions.end(), lower_extension(e.path())) == extensions.end())
      return;
    out.push_back(fs::relative(e.path(), dir).generic_string());
  };
  for (const fs::path& root : roots()) {
    const fs::path dir = root / folder;
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) continue;
    if (recursive) {
      for (const auto& e : fs::recursive_directory_iterator(dir, ec)) take(dir, e);
    } else {
      for (const auto& e : fs::directory_iterator(dir, ec)) take(dir, e);
    }
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

inline const std::vector<std::string>& mesh_extensions() {
  static const std::vector<std::string> ext = {".obj", ".off", ".ply"};
  return ext;
}

}  // namespace unfold::corpus
