#pragma once
// The triangle mesh type shared by the surface, topology and conformal stages: double-precision
// points in LPS mm, with status flags so that faces and vertices can be deleted and collected.
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

namespace colonflat {

struct SurfaceTraits : public OpenMesh::DefaultTraits {
  using Point = OpenMesh::Vec3d;
  using Normal = OpenMesh::Vec3d;
  VertexAttributes(OpenMesh::Attributes::Status | OpenMesh::Attributes::Normal);
  FaceAttributes(OpenMesh::Attributes::Status | OpenMesh::Attributes::Normal);
  EdgeAttributes(OpenMesh::Attributes::Status);
  HalfedgeAttributes(OpenMesh::Attributes::Status | OpenMesh::Attributes::PrevHalfedge);
};

using SurfaceMesh = OpenMesh::TriMesh_ArrayKernelT<SurfaceTraits>;

}  // namespace colonflat
