// unfold_layout_check [--list N] FILE...: the defects of the UV layouts stored in files the tool
// wrote (unfold/layout_defects.h, read back by written_layout.h), one JSON line per file, summed
// over its meshes; --list N first prints up to N defective faces of each mesh with their UVs (to
// stderr). Exit 1 when a file cannot be read.
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "written_layout.h"

int main(int argc, char** argv) {
  int rc = 0, list = 0, first = 1;
  if (argc > 2 && std::strcmp(argv[1], "--list") == 0) list = std::atoi(argv[2]), first = 3;
  for (int i = first; i < argc; ++i) {
    auto layouts = unfold::atlas_test::read_written_layouts(argv[i]);
    if (!layouts.ok()) {
      std::fprintf(stderr, "%s: %s\n", argv[i], layouts.status().ToString().c_str());
      rc = 1;
      continue;
    }
    unfold::LayoutDefects sum;
    for (const auto& l : *layouts) {
      std::vector<char> defect;
      const unfold::LayoutDefects d = unfold::measure_layout_defects(l.mesh, l.uv, &defect);
      for (std::size_t f = 0, shown = 0; f < defect.size() && shown < static_cast<std::size_t>(list); ++f) {
        if (!defect[f]) continue;
        ++shown;
        std::fprintf(stderr, "%s %s face %zu:%s%s", argv[i], l.name.c_str(), f, defect[f] & 1 ? " flipped" : "",
                     defect[f] & 2 ? " overlapping" : "");
        for (const int* v = l.mesh.face_begin(f); v != l.mesh.face_begin(f) + l.mesh.face_size(f); ++v)
          std::fprintf(stderr, " (%.9g, %.9g)", l.uv[*v][0], l.uv[*v][1]);
        std::fprintf(stderr, "\n");
      }
      sum.faces += d.faces;
      sum.islands += d.islands;
      sum.flipped_faces += d.flipped_faces;
      sum.overlapping_faces += d.overlapping_faces;
      sum.inconsistent_winding_faces += d.inconsistent_winding_faces;
      sum.mirrored_island_faces += d.mirrored_island_faces;
    }
    std::printf(
        "{\"file\": \"%s\", \"meshes\": %zu, \"faces\": %d, \"islands\": %d, \"flipped_faces\": %d, "
        "\"overlapping_faces\": %d, \"inconsistent_winding_faces\": %d, \"mirrored_island_faces\": %d}\n",
        argv[i], layouts->size(), sum.faces, sum.islands, sum.flipped_faces, sum.overlapping_faces,
        sum.inconsistent_winding_faces, sum.mirrored_island_faces);
  }
  return rc;
}
