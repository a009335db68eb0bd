// Reading and writing point clouds, meshes and curve networks. The format comes from the file
// extension. Every reader reports malformed input as InputError naming the file and the line
// (text formats) or byte offset (binary formats); every writer is atomic (temporary file beside
// the target, renamed on success), so a failure never leaves a partial file.
// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once

#include "core/types.hpp"

#include <cstddef>
#include <string>
#include <string_view>

namespace primrecon::io {

enum class Format { ply, xyz, off, obj, stl };

// .ply, .xyz/.pts/.txt, .off, .obj, .stl (case-insensitive); UsageError for anything else.
Format format_from_path(const std::string& path);
// Lists the extensions, for help texts.
std::string supported_extensions();

struct ReadOptions {
  // Drop points with NaN or infinite coordinates instead of failing (faces that use them are
  // dropped too). Default false: such points are an InputError.
  bool drop_invalid = false;
};

struct ReadReport {
  std::size_t dropped_invalid_points = 0;
  std::size_t dropped_faces = 0;
  std::size_t merged_vertices = 0;  // STL: coincident corners merged into one vertex
};

// Reads any supported format. Point-only formats give a mesh without faces. PLY vertex
// properties nx/ny/nz become vertex_normals, red/green/blue vertex_colors, other integer
// properties vertex_labels and other float properties vertex_scalars; face properties other than
// the index list become face_labels. Throws InputError for zero points.
TriangleMesh read_mesh(const std::string& path, const ReadOptions& options = {}, ReadReport* report = nullptr);

// Reads points (a mesh's vertices, with its per-vertex attributes).
PointCloud read_point_cloud(const std::string& path, const ReadOptions& options = {},
                            ReadReport* report = nullptr);

// Curve networks: PLY `edge` elements (vertex1 vertex2, other integer properties become
// edge_labels) or OBJ `l` lines (polylines split into edges). InputError when there are no edges.
CurveNetwork read_curves(const std::string& path, const ReadOptions& options = {}, ReadReport* report = nullptr);

// The same readers over bytes already in memory (fuzzers, tests); `name` stands for the file in
// error messages.
TriangleMesh read_mesh_from_memory(std::string_view bytes, Format format, const std::string& name,
                                   const ReadOptions& options = {}, ReadReport* report = nullptr);
CurveNetwork read_curves_from_memory(std::string_view bytes, Format format, const std::string& name,
                                     const ReadOptions& options = {}, ReadReport* report = nullptr);

struct WriteOptions {
  bool ascii = false;             // PLY only: ascii instead of binary little-endian (default binary)
  bool single_precision = false;  // PLY only: float instead of double coordinates (default double)
};

// PLY writes normals, colours, labels and scalars; XYZ writes positions and normals; OBJ/OFF
// write positions (and OBJ normals). UsageError for a format that cannot hold the data (STL).
void write_point_cloud(const std::string& path, const PointCloud& cloud, const WriteOptions& options = {});
void write_mesh(const std::string& path, const TriangleMesh& mesh, const WriteOptions& options = {});
// PLY (vertex + edge elements) or OBJ (`l` lines).
void write_curves(const std::string& path, const CurveNetwork& curves, const WriteOptions& options = {});

// Any text (reports, JSON), with the same atomic temporary-and-rename as the writers above.
void write_text(const std::string& path, std::string_view text);

PointCloud to_point_cloud(const TriangleMesh& mesh);
PointCloud to_point_cloud(TriangleMesh&& mesh);

}  // namespace primrecon::io
