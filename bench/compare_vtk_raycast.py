#!/usr/bin/python3
"""VTK's GPU ray cast mapper on the endoluminal view: the peer for the 3D view's render time.

    ./scripts/install-deps.sh --bench
    /usr/bin/python3 bench/compare_vtk_raycast.py CT.nii CAMERA_X,Y,Z TARGET_X,Y,Z \\
        [--size 512] [--fov 90] [--repeats 10] [--blend iso|composite] [--out view.png]
    /usr/bin/python3 bench/compare_vtk_raycast.py --from-centerline STUDY_DIR [--at 300] [--ahead 20] \\
        [--size 512] [--fov 90] [--repeats 10] [--out view.png]

Renders the product's endoluminal view with vtkGPUVolumeRayCastMapper: a perspective camera at
CAMERA looking at TARGET (both DICOM LPS mm, like EndoluminalRequest), vertical field of view
--fov, the wall as the first crossing of -500 HU (isosurface blend mode; --blend composite: a
sharp opacity step at -500 HU instead), Phong shading with the product's defaults (ambient 0.25,
diffuse 0.75, specular 0.2, power 24, headlight), tissue colour, size x size pixels, 0.5 mm ray
step. Prints the first render (texture upload and shader compile included) and the median and
min of --repeats re-renders of the same view, each including the pixel readback
(vtkWindowToImageFilter), so that it compares with the 'endoluminal 512²' rows of
build/bench/bench_render (whose times include the readback too).

--from-centerline STUDY_DIR reads STUDY_DIR/cleansed.nii and STUDY_DIR/centerline.json
({"segments":[{"points_lps":[[x,y,z],...],"arclength_mm":[...]}]}): the camera is centerline
sample --at of --segment, the target the first sample --ahead mm further along it (looking along
the colon). A CT path given as well overrides STUDY_DIR/cleansed.nii.

Frames. vtkNIFTIImageReader's image lives in VTK data coordinates x = origin + spacing * index
(it reverses the slice order when qfac = -1), and GetSFormMatrix() / GetQFormMatrix() map those
coordinates to NIfTI RAS mm (sform when sform_code > 0, else qform). Our NIfTI files map index to
RAS, and LPS = diag(-1, -1, 1) RAS, so a point goes to VTK's frame as
    x_vtk = M^-1 . diag(-1, -1, 1, 1) . (x_lps, 1),
and directions (the view up) by M^-1's linear part. The script checks the conversion: it reads
the CT a second time without VTK (the NIfTI-1 header's sform/qform and index arithmetic, in LPS)
and prints the HU that both paths sample at the camera (air, < -800 HU), the target, and around
the first -500 HU crossing of the central ray (the wall, marched in LPS); they must agree.

Headless. Debian's VTK 9.1 is built for X (GLX) only: it has no vtkEGLRenderWindow or
vtkOSOpenGLRenderWindow, and a vtkGenericOpenGLRenderWindow on our own EGL context fails since
Debian's GLEW (a GLX build) refuses to initialise without a GLX display. So without $DISPLAY the
script starts a private Xvfb (Debian package xvfb) and renders offscreen (an FBO; the X server
only supplies the GLX context) with Mesa's llvmpipe, like the product's EGL renderer. A VTK
that has an EGL or OSMesa window class renders headless without Xvfb.
"""
import argparse
import gzip
import json
import math
import os
import shutil
import statistics
import subprocess
import sys
import time

import numpy as np

LPS_FROM_RAS = np.diag([-1.0, -1.0, 1.0, 1.0])
TISSUE_RGB = (0.87, 0.58, 0.50)  # ShadingOptions::tissue_rgb
WALL_HU = -500.0


class UsageError(Exception):
    pass


def parse_point(text: str, what: str) -> np.ndarray:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise UsageError(f"{what} must be X,Y,Z (LPS mm), got '{text}'")
    return np.array(values)


def centerline_view(study: str, at: int, ahead_mm: float, segment: int):
    path = os.path.join(study, "centerline.json")
    try:
        with open(path, encoding="utf-8") as f:
            doc = json.load(f)
        seg = doc["segments"][segment]
        points = np.asarray(seg["points_lps"], dtype=float)
    except (OSError, ValueError, KeyError, IndexError, TypeError) as e:
        raise UsageError(f"cannot read segment {segment} of {path}: {e}") from e
    if points.ndim != 2 or points.shape[1] != 3 or len(points) < 2:
        raise UsageError(f"{path}: segment {segment} has no points_lps")
    if not 0 <= at < len(points) - 1:
        raise UsageError(f"--at {at} is outside the centerline (0..{len(points) - 2})")
    if "arclength_mm" in seg and len(seg["arclength_mm"]) == len(points):
        arc = np.asarray(seg["arclength_mm"], dtype=float)
    else:
        arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
    ahead = np.nonzero(arc >= arc[at] + ahead_mm)[0]
    to = int(ahead[0]) if len(ahead) else len(points) - 1
    return points[at], points[to], to, arc[to] - arc[at]


# ---------------------------------------------------------------------------------------------
# The independent reading of the CT (no VTK): NIfTI-1 header, index arithmetic in LPS.

class NiftiFile:
    def __init__(self, path: str):
        opener = gzip.open if path.endswith(".gz") else open
        with opener(path, "rb") as f:
            raw = f.read()
        if len(raw) < 348:
            raise ValueError("shorter than a NIfTI-1 header")
        for endian in "<>":
            if np.frombuffer(raw, endian + "i4", 1, 0)[0] == 348:
                break
        else:
            raise ValueError("not a NIfTI-1 file (sizeof_hdr != 348)")

        def get(fmt, offset, count=1):
            return np.frombuffer(raw, endian + fmt, count, offset)

        dim = get("i2", 40, 8)
        self.dims = [int(d) for d in dim[1:4]]
        dtypes = {2: "u1", 4: "i2", 8: "i4", 16: "f4", 64: "f8", 256: "i1", 512: "u2", 768: "u4"}
        code = int(get("i2", 70)[0])
        if code not in dtypes:
            raise ValueError(f"unsupported NIfTI datatype {code}")
        pixdim = get("f4", 76, 8)
        offset = int(get("f4", 108)[0])
        slope, inter = float(get("f4", 112)[0]), float(get("f4", 116)[0])
        count = self.dims[0] * self.dims[1] * self.dims[2]
        data = np.frombuffer(raw, endian + dtypes[code], count, offset)
        self.data = data.reshape(self.dims[2], self.dims[1], self.dims[0]).astype(np.float32)
        if slope != 0 and (slope != 1 or inter != 0):
            self.data = self.data * slope + inter
        qform_code, sform_code = int(get("i2", 252)[0]), int(get("i2", 254)[0])
        ras = np.eye(4)
        if sform_code > 0:
            ras[0], ras[1], ras[2] = get("f4", 280, 4), get("f4", 296, 4), get("f4", 312, 4)
        elif qform_code > 0:
            b, c, d = (float(v) for v in get("f4", 256, 3))
            a = math.sqrt(max(0.0, 1 - b * b - c * c - d * d))
            rot = np.array([[a*a + b*b - c*c - d*d, 2*(b*c - a*d), 2*(b*d + a*c)],
                            [2*(b*c + a*d), a*a + c*c - b*b - d*d, 2*(c*d - a*b)],
                            [2*(b*d - a*c), 2*(c*d + a*b), a*a + d*d - c*c - b*b]])
            qfac = -1.0 if pixdim[0] < 0 else 1.0
            ras[:3, :3] = rot @ np.diag([pixdim[1], pixdim[2], qfac * pixdim[3]])
            ras[:3, 3] = get("f4", 268, 3)
        else:
            ras[:3, :3] = np.diag(pixdim[1:4])
        self.index_from_lps = np.linalg.inv(LPS_FROM_RAS @ ras)

    def hu(self, lps) -> float:
        """Trilinear HU at an LPS point; nan outside the grid."""
        i, j, k = (self.index_from_lps @ np.append(lps, 1.0))[:3]
        nx, ny, nz = self.dims
        if not (0 <= i <= nx - 1 and 0 <= j <= ny - 1 and 0 <= k <= nz - 1):
            return float("nan")
        i0, j0, k0 = min(int(i), nx - 2), min(int(j), ny - 2), min(int(k), nz - 2)
        fi, fj, fk = i - i0, j - j0, k - k0
        c = self.data[k0:k0 + 2, j0:j0 + 2, i0:i0 + 2]
        c = c[0] * (1 - fk) + c[1] * fk
        c = c[0] * (1 - fj) + c[1] * fj
        return float(c[0] * (1 - fi) + c[1] * fi)

    def first_hit(self, camera, forward, threshold, max_mm=500.0, step=0.25):
        """Distance to the first air -> wall crossing along the ray, or None."""
        prev_t, prev = 0.0, self.hu(camera)
        t = step
        while t <= max_mm:
            v = self.hu(camera + t * forward)
            if math.isnan(v):
                return None
            if prev < threshold <= v:
                return prev_t + (threshold - prev) / (v - prev) * (t - prev_t)
            prev_t, prev, t = t, v, t + step
        return None


# ---------------------------------------------------------------------------------------------
# Headless OpenGL for VTK.

def headless_display(vtk):
    """Returns (how, Xvfb process or None); raises UsageError when VTK cannot render here."""
    for name in ("vtkEGLRenderWindow", "vtkOSOpenGLRenderWindow"):
        if hasattr(vtk, name):
            return f"{name} (headless build)", None
    if os.environ.get("DISPLAY"):
        return f"X display {os.environ['DISPLAY']}", None
    xvfb = shutil.which("Xvfb")
    if not xvfb:
        raise UsageError("this VTK renders through X (GLX) only and there is no $DISPLAY: install "
                         "Debian's xvfb package (apt-get install xvfb) or run under a display")
    read_fd, write_fd = os.pipe()
    proc = subprocess.Popen([xvfb, "-displayfd", str(write_fd), "-screen", "0", "640x480x24",
                             "-nolisten", "tcp"], pass_fds=(write_fd,),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(write_fd)
    number = b""
    with os.fdopen(read_fd, "rb") as r:
        while not number.endswith(b"\n"):
            chunk = r.read(1)
            if not chunk:
                break
            number += chunk
    if not number.strip().isdigit():
        proc.terminate()
        proc.wait()
        raise UsageError("Xvfb did not start (no display number on -displayfd)")
    os.environ["DISPLAY"] = ":" + number.decode().strip()
    return f"private Xvfb {os.environ['DISPLAY']}", proc


def gl_strings(window) -> dict:
    out = {}
    for line in window.ReportCapabilities().splitlines():
        for key in ("renderer", "version", "vendor"):
            prefix = f"OpenGL {key} string:"
            if line.startswith(prefix):
                out[key] = line[len(prefix):].strip()
    return out


# ---------------------------------------------------------------------------------------------

def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("args", nargs="*", metavar="CT CAMERA TARGET",
                   help="CT.nii[.gz] and the camera and target as X,Y,Z in LPS mm")
    p.add_argument("--from-centerline", metavar="STUDY_DIR",
                   help="camera and target on STUDY_DIR/centerline.json, CT STUDY_DIR/cleansed.nii")
    p.add_argument("--at", type=int, default=300, help="centerline sample of the camera (300)")
    p.add_argument("--ahead", type=float, default=20.0,
                   help="target this many mm further along the centerline (20)")
    p.add_argument("--segment", type=int, default=0, help="centerline segment (0)")
    p.add_argument("--size", type=int, default=512, help="image width = height, pixels (512)")
    p.add_argument("--fov", type=float, default=90.0, help="vertical field of view, degrees (90)")
    p.add_argument("--repeats", type=int, default=10, help="timed re-renders (10)")
    p.add_argument("--blend", choices=("iso", "composite"), default="iso",
                   help="isosurface blend at -500 HU (default) or composite with an opacity step")
    p.add_argument("--step", type=float, default=0.5, help="ray sample distance, mm (0.5)")
    p.add_argument("--out", metavar="PNG", help="write the (last) rendered image")
    a = p.parse_args(argv)
    if a.from_centerline:
        if len(a.args) > 1:
            raise UsageError("with --from-centerline give at most the CT path")
        ct = a.args[0] if a.args else os.path.join(a.from_centerline, "cleansed.nii")
        camera, target, to, along = centerline_view(a.from_centerline, a.at, a.ahead, a.segment)
        a.view_note = (f"centerline samples {a.at} -> {to} ({along:.1f} mm along) "
                       f"of {a.from_centerline}")
    else:
        if len(a.args) != 3:
            raise UsageError("give CT CAMERA_X,Y,Z TARGET_X,Y,Z, or --from-centerline STUDY_DIR")
        ct = a.args[0]
        camera, target = parse_point(a.args[1], "CAMERA"), parse_point(a.args[2], "TARGET")
        a.view_note = "camera and target from the command line"
    if not 16 <= a.size <= 8192:
        raise UsageError(f"--size must be in [16, 8192], got {a.size}")
    if not 0 < a.fov < 170:
        raise UsageError(f"--fov must be in (0, 170) degrees, got {a.fov}")
    if a.repeats < 1:
        raise UsageError(f"--repeats must be at least 1, got {a.repeats}")
    if not a.step > 0:
        raise UsageError(f"--step must be positive, got {a.step}")
    if np.linalg.norm(target - camera) < 1e-6:
        raise UsageError("the camera and the target coincide")
    if not os.path.isfile(ct) or not os.access(ct, os.R_OK):
        raise UsageError(f"cannot read the CT '{ct}'")
    a.ct, a.camera, a.target = ct, camera, target
    return a


def view_up_lps(forward):
    """The product's default up hint (ray_uniforms.cpp): anterior, or superior along y."""
    hint = np.array([0.0, -1.0, 0.0])
    if abs(forward @ hint) > 0.95:
        hint = np.array([0.0, 0.0, 1.0])
    up = hint - (hint @ forward) * forward
    return up / np.linalg.norm(up)


def run(a) -> int:
    import vtk
    from vtk.util.numpy_support import vtk_to_numpy

    version = vtk.vtkVersion.GetVTKVersion()
    how, xvfb = headless_display(vtk)
    try:
        return render(a, vtk, vtk_to_numpy, version, how)
    finally:
        if xvfb is not None:
            xvfb.terminate()
            xvfb.wait()


def render(a, vtk, vtk_to_numpy, version, how) -> int:
    # --- the CT through VTK
    vtk.vtkObject.GlobalWarningDisplayOff()
    start = time.perf_counter()
    reader = vtk.vtkNIFTIImageReader()
    reader.SetFileName(a.ct)
    reader.Update()
    read_s = time.perf_counter() - start
    image = reader.GetOutput()
    dims = image.GetDimensions()
    if reader.GetErrorCode() or dims[0] < 2 or dims[1] < 2 or dims[2] < 2:
        print(f"error: vtkNIFTIImageReader cannot read '{a.ct}'", file=sys.stderr)
        return 2
    header = reader.GetNIFTIHeader()
    use_sform = header.GetSFormCode() > 0
    matrix = reader.GetSFormMatrix() if use_sform else reader.GetQFormMatrix()
    ras_from_vtk = np.eye(4)
    if matrix is not None:
        ras_from_vtk = np.array([[matrix.GetElement(i, j) for j in range(4)] for i in range(4)])
    vtk_from_lps = np.linalg.inv(LPS_FROM_RAS @ ras_from_vtk)
    frame_note = ("sform" if use_sform else "qform" if matrix is not None else "no matrix") + \
        f", qfac {reader.GetQFac():g}"
    mirrored = np.linalg.det(vtk_from_lps[:3, :3]) < 0

    def to_vtk(p):
        return (vtk_from_lps @ np.append(p, 1.0))[:3]

    def to_vtk_dir(d):
        v = vtk_from_lps[:3, :3] @ d
        return v / np.linalg.norm(v)

    # HU <-> stored values (vtkNIFTIImageReader leaves scl_slope / scl_inter to the caller)
    slope, inter = reader.GetRescaleSlope(), reader.GetRescaleIntercept()
    if slope == 0:
        slope, inter = 1.0, 0.0

    def stored(hu):
        return (hu - inter) / slope

    def vtk_hu(points_lps):
        pts = vtk.vtkPoints()
        for p in points_lps:
            pts.InsertNextPoint(*to_vtk(p))
        poly = vtk.vtkPolyData()
        poly.SetPoints(pts)
        probe = vtk.vtkProbeFilter()
        probe.SetInputData(poly)
        probe.SetSourceData(image)
        probe.Update()
        out = probe.GetOutput()
        values = vtk_to_numpy(out.GetPointData().GetScalars()).astype(float) * slope + inter
        valid = vtk_to_numpy(out.GetPointData().GetArray(probe.GetValidPointMaskArrayName()))
        return [v if ok else float("nan") for v, ok in zip(values, valid)]

    # --- the frame check against the independent reading
    camera, target = a.camera, a.target
    forward = (target - camera) / np.linalg.norm(target - camera)
    print(f"view: {a.view_note}")
    print(f"  camera LPS {np.round(camera, 2).tolist()}, target LPS {np.round(target, 2).tolist()}"
          f", {np.linalg.norm(target - camera):.1f} mm apart")
    print(f"CT: {a.ct}, {dims[0]}x{dims[1]}x{dims[2]}, spacing "
          f"{', '.join(f'{s:g}' for s in image.GetSpacing())} mm, VTK frame from the {frame_note}"
          f", read in {read_s:.2f} s")
    print(f"  camera in VTK's frame {np.round(to_vtk(camera), 2).tolist()}, "
          f"target {np.round(to_vtk(target), 2).tolist()}")
    try:
        nifti = NiftiFile(a.ct)
    except (OSError, ValueError) as e:
        nifti = None
        print(f"  (no independent frame check: {e})")
    checks = [("camera", camera), ("target", target)]
    hit = nifti.first_hit(camera, forward, WALL_HU) if nifti else None
    if hit is not None:
        checks += [(f"wall hit -1 mm ({hit:.1f} mm ahead)", camera + (hit - 1) * forward),
                   ("wall hit", camera + hit * forward),
                   ("wall hit +1 mm", camera + (hit + 1) * forward)]
    through_vtk = vtk_hu([p for _, p in checks])
    worst = 0.0
    for (name, p), v in zip(checks, through_vtk):
        f = nifti.hu(p) if nifti else float("nan")
        worst = max(worst, abs(v - f)) if not (math.isnan(v) or math.isnan(f)) else worst
        print(f"  HU at {name:32s} VTK probe {v:8.1f}   file index arithmetic {f:8.1f}")
    if nifti and hit is None:
        print("  no -500 HU crossing along the central ray within 500 mm")
    camera_hu = through_vtk[0]
    if math.isnan(camera_hu):
        print("error: the camera is outside the CT (check the frame of CAMERA: LPS mm)",
              file=sys.stderr)
        return 2
    if camera_hu >= -800:
        print(f"warning: the camera is not in air ({camera_hu:.0f} HU >= -800)")
    if worst > 5:
        print(f"warning: VTK's frame and the file's disagree by up to {worst:.0f} HU")
    if mirrored:
        print("warning: VTK's frame is mirrored against LPS; the image is mirrored against ours")

    # --- the scene
    ren = vtk.vtkRenderer()
    ren.SetBackground(0, 0, 0)
    window = vtk.vtkRenderWindow()
    window.SetOffScreenRendering(1)
    window.SetMultiSamples(0)
    window.SetSize(a.size, a.size)
    window.AddRenderer(ren)

    mapper = vtk.vtkGPUVolumeRayCastMapper()
    mapper.SetInputConnection(reader.GetOutputPort())
    mapper.SetAutoAdjustSampleDistances(0)
    mapper.SetSampleDistance(a.step)
    mapper.SetUseJittering(0)
    prop = vtk.vtkVolumeProperty()
    prop.SetInterpolationTypeToLinear()
    prop.ShadeOn()
    prop.SetAmbient(0.25)
    prop.SetDiffuse(0.75)
    prop.SetSpecular(0.2)
    prop.SetSpecularPower(24)
    colour = vtk.vtkColorTransferFunction()
    colour.AddRGBPoint(stored(-1024), *TISSUE_RGB)
    colour.AddRGBPoint(stored(3071), *TISSUE_RGB)
    prop.SetColor(colour)
    opacity = vtk.vtkPiecewiseFunction()
    if a.blend == "iso":
        mapper.SetBlendModeToIsoSurface()
        prop.GetIsoSurfaceValues().SetValue(0, stored(WALL_HU))
        opacity.AddPoint(stored(-1024), 1.0)
        opacity.AddPoint(stored(3071), 1.0)
        blend = "isosurface blend at -500 HU"
    else:
        mapper.SetBlendModeToComposite()
        opacity.AddPoint(stored(-1024), 0.0)
        opacity.AddPoint(stored(WALL_HU - 1), 0.0)
        opacity.AddPoint(stored(WALL_HU), 1.0)
        opacity.AddPoint(stored(3071), 1.0)
        blend = "composite, opacity step at -500 HU"
    prop.SetScalarOpacity(opacity)
    volume = vtk.vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(prop)
    ren.AddVolume(volume)

    cam = ren.GetActiveCamera()
    cam.SetPosition(*to_vtk(camera))
    cam.SetFocalPoint(*to_vtk(target))
    cam.SetViewUp(*to_vtk_dir(view_up_lps(forward)))
    cam.SetViewAngle(a.fov)  # vertical, like EndoluminalRequest::fov_deg
    cam.SetClippingRange(0.1, 500.0)  # the product's max_distance_mm
    ren.SetLightFollowCamera(1)  # the default headlight

    grab = vtk.vtkWindowToImageFilter()
    grab.SetInput(window)
    grab.SetInputBufferTypeToRGBA()
    grab.ReadFrontBufferOff()
    grab.ShouldRerenderOff()

    def frame():
        window.Render()
        grab.Modified()
        grab.Update()
        return vtk_to_numpy(grab.GetOutput().GetPointData().GetScalars())

    start = time.perf_counter()
    pixels = frame()
    first = time.perf_counter() - start
    times = []
    for i in range(a.repeats):
        cam.Azimuth(1e-3 if i % 2 == 0 else -1e-3)  # a new view: VTK must render again
        start = time.perf_counter()
        pixels = frame()
        times.append(time.perf_counter() - start)
    gl = gl_strings(window)
    cls = window.GetClassName()
    mapper_cls = mapper.GetClassName()

    # --- what it shows
    rgb = pixels[:, :3].astype(np.int32)
    wall = rgb.max(axis=1) > 0
    centre = rgb.reshape(a.size, a.size, 3)[a.size // 2, a.size // 2]
    print(f"render: {mapper_cls}, {blend}, step {a.step:g} mm, shading 0.25/0.75/0.2/24, "
          f"fov {a.fov:g} deg, {how}, {gl.get('version', '?')}")
    mean_rgb = np.round(rgb[wall].mean(axis=0)).astype(int).tolist() if wall.any() else "-"
    print(f"image: {wall.mean() * 100:.1f} % of the pixels show the wall (non-background), "
          f"mean RGB of those {mean_rgb}, centre pixel RGB {centre.tolist()}")
    if a.out:
        out = grab.GetOutput()
        if mirrored:
            flip = vtk.vtkImageFlip()
            flip.SetInputData(out)
            flip.SetFilteredAxis(0)
            flip.Update()
            out = flip.GetOutput()
        writer = vtk.vtkPNGWriter()
        writer.SetFileName(a.out)
        writer.SetInputData(out)
        writer.Write()
        if writer.GetErrorCode():
            print(f"error: cannot write '{a.out}'", file=sys.stderr)
            return 2
        print(f"wrote {a.out}")
    try:
        with open("/proc/loadavg", encoding="ascii") as f:
            load = " ".join(f.read().split()[:3])
    except OSError:
        load = "?"
    threads = os.environ.get("LP_NUM_THREADS")
    print(f"{os.cpu_count()} CPUs, load average {load}"
          + (f", LP_NUM_THREADS={threads}" if threads else ""))
    print()
    print("| peer | first | median | min | size |\n|---|---|---|---|---|")
    print(f"| VTK {version} vtkGPUVolumeRayCastMapper, {cls}, {gl.get('renderer', '?')} | "
          f"{first * 1e3:.1f} ms | {statistics.median(times) * 1e3:.1f} ms | "
          f"{min(times) * 1e3:.1f} ms | {a.size}x{a.size} |")
    print(f"VTK {version} vtkGPUVolumeRayCastMapper, {cls}, {gl.get('renderer', '?')}: "
          f"first {first * 1e3:.1f} ms, median {statistics.median(times) * 1e3:.1f} ms, "
          f"min {min(times) * 1e3:.1f} ms (of {a.repeats}), size {a.size}x{a.size}")
    if not wall.any():
        print("error: the image is empty (no wall rendered)", file=sys.stderr)
        return 1
    return 0


def main() -> int:
    if len(sys.argv) < 2:
        print(__doc__)
        return 2
    try:
        a = parse_args(sys.argv[1:])
        return run(a)
    except UsageError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
