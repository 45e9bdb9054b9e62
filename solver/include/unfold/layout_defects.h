// Defects of a UV layout as a file stores it (method.md §8.3): what a user sees as mirrored or
// doubly used texels, counted on the coordinates as written (OBJ vt, PLY float, glTF float /
// normalized-integer / Draco-decoded TEXCOORD), with exact orientation signs, so that a count
// made on the read-back file and the writer's stats are the same number.
//
// The mesh is the file's: one vertex per stored (position, UV) pair, its faces in the file's
// winding, fanned from their first corner. Triangles of zero 3D area (relative to their longest
// edge) are left out: they have no orientation to keep.
#pragma once

#include <array>
#include <vector>

#include "unfold/mesh.h"
#include "unfold/metrics.h"

namespace unfold {

struct LayoutDefects {
  int faces = 0;    // faces of the mesh
  int islands = 0;  // UV islands: triangles joined by edges whose two ends share position and UV
  // Faces with a triangle whose UV orientation, taken relative to its surface's consistent
  // winding, disagrees with the majority of its island, or whose UV area is exactly zero.
  int flipped_faces = 0;
  // Faces with a triangle whose UV interior meets another face's (shared edges and vertices do
  // not count; the same triangle or polygon written twice with the same UVs, a double-sided
  // copy, neither).
  int overlapping_faces = 0;
  // Faces the file winds against their surface neighbours: on each surface piece (triangles
  // joined by 3D edges that two triangles share, or by UV edges), the faces of the minority
  // winding. Their layout is counted relative to their neighbours: not flipped when their texels
  // continue their neighbours' (their UV turns the other way round in the file's winding).
  int inconsistent_winding_faces = 0;
  // Faces of islands whose majority runs clockwise relative to their surface's winding: the
  // whole island mirrored as seen from the front faces (none of these is counted as flipped).
  int mirrored_island_faces = 0;
};

// `uv` has one entry per mesh vertex. face_defect, when given, gets one flag per face: 1 when
// the face is flipped, 2 when it overlaps, 3 both.
LayoutDefects measure_layout_defects(const PolygonMesh& mesh, const std::vector<Vec2d>& uv,
                                     std::vector<char>* face_defect = nullptr);

// measure_layout_defects(mesh, uv).inconsistent_winding_faces without the UV passes (islands,
// flips, overlaps): how the faces are wound, which the UVs only join.
int count_inconsistent_winding_faces(const PolygonMesh& mesh, const std::vector<Vec2d>& uv);

// The metrics of a layout as stored: compute_metrics, with flipped_faces and overlapping_faces
// those of measure_layout_defects (what a reader of the file counts). *defects gets the rest.
Metrics metrics_as_stored(const PolygonMesh& mesh, const std::vector<Vec2d>& uv,
                          LayoutDefects* defects = nullptr);

// The UVs rounded to what every writer stores exactly: multiples of 2^-24 in [0,1] are 32-bit
// floats, and so are 1 - u (glTF's v from the top), and OBJ's shortest decimal reads back as the
// same double, so that the defects measured on the rounded UVs are those of every written file
// (Draco's coarser quantization is checked by the glTF writer). `uv` has one entry per vertex of
// `mesh`, whose faces run counter-clockwise in UV as laid out. A face that rounding flips or
// collapses (a sliver thinner than the grid) has a corner nudged to a neighbouring grid point
// where every face around it keeps its orientation; a corner closer than 2^-20 (0.001 texel at
// 1024) to another face's triangle, or inside it (a T-junction of the input, the two sides of a
// cut laid out touching), is moved 2^-19 off it where every face around it keeps its
// orientation, so that Draco coordinates of 22 bits and more cannot round it inside. Returns the
// number of corners so moved.
int round_to_stored_grid(const PolygonMesh& mesh, std::vector<Vec2d>* uv);

// Euclidean distance between two UV triangles (corner triples in either winding), 0 when they
// meet or overlap: disjoint convex sets are closest at a vertex of one and an edge of the other.
// Plain double arithmetic (a gap of a texel, not a sign, is what it measures); used to check the
// padding between charts (tests/atlas/pack_test.cc, bench/atlas_measure.cc).
double uv_triangle_distance(const std::array<Vec2d, 3>& s, const std::array<Vec2d, 3>& t);

}  // namespace unfold
