#!/usr/bin/python3
"""VTK's flying edges on a CT volume: the peer for the surface stage's extraction throughput.

    ./scripts/install-deps.sh --bench
    /usr/bin/python3 bench/compare_flying_edges.py STUDY_DIR/cleansed.nii [-500]

Prints the iso-surface time, Mvoxel/s over the whole grid and the triangle count; compare with
the 'iso-surface' row of build/bench/bench_surface on the same phantom size.
"""
import sys
import time

import vtk


def main() -> int:
    if len(sys.argv) < 2:
        print(__doc__)
        return 2
    iso = float(sys.argv[2]) if len(sys.argv) > 2 else -500.0
    reader = vtk.vtkNIFTIImageReader()
    reader.SetFileName(sys.argv[1])
    reader.Update()
    image = reader.GetOutput()
    dims = image.GetDimensions()
    voxels = dims[0] * dims[1] * dims[2]
    surface = vtk.vtkFlyingEdges3D()
    surface.SetInputData(image)
    surface.SetValue(0, iso)
    surface.ComputeNormalsOff()
    surface.ComputeGradientsOff()
    surface.ComputeScalarsOff()
    best = float("inf")
    for _ in range(3):
        surface.Modified()
        start = time.perf_counter()
        surface.Update()
        best = min(best, time.perf_counter() - start)
    triangles = surface.GetOutput().GetNumberOfCells()
    print(f"VTK {vtk.vtkVersion.GetVTKVersion()} flying edges, {dims[0]}x{dims[1]}x{dims[2]}, iso {iso} HU, "
          f"{vtk.vtkSMPTools.GetEstimatedNumberOfThreads()} threads")
    print(f"best of 3: {best:.3f} s, {voxels / best / 1e6:.0f} Mvoxel/s, {triangles} triangles")
    return 0


if __name__ == "__main__":
    sys.exit(main())
