// The command line: what `unfold --help` says, and argv parsed into Args.
#pragma once

#include <cstdio>
#include <optional>
#include <string>
#include <vector>

namespace unfold::cli {

struct Args {
  std::string input;
  std::optional<std::string> output, preset, options, stats, threads_text;
  int threads = 0;  // --threads: 0 = one per core
  bool quiet = false;
  bool embed = false;
  std::optional<bool> draco;  // --draco / --no-draco
  bool open_floor = false;    // voxel input: drop the surfels on the grid's floor (z = 0, facing -z)
  bool repack = false;        // --repack: the options' "mode": "repack" (repack_input.cc)
  bool bake = false;          // --bake: the options' "bake": true (glTF, with overwrite)
  // --uv-png FILE: a picture of the result's UV layout (unfold/uvimage/uv_image.h), the same
  // bytes as the service's GET /v1/jobs/{id}/uv.png for the same input and options.
  std::optional<std::string> uv_png, uv_png_color_text, uv_png_size_text;
  std::string uv_png_color = "chart";  // --uv-png-color, checked
  int uv_png_size = 1024;              // --uv-png-size, checked
};

// Parses argv into *args. Returns -1 to go on, else the exit code (help/version: 0, errors: 2).
int parse_args(int argc, char** argv, Args* args);
void print_usage(std::FILE* to);

// "a, b, c".
std::string join(const std::vector<std::string>& names);
// ".obj" for "dir/Mesh.OBJ"; "" without an extension.
std::string lower_extension(const std::string& path);

}  // namespace unfold::cli
