"""marey: assets, clip sampling, skinning and robot IK from Python, with numpy.

    >>> import marey
    >>> a = marey.load("Fox.glb")
    >>> W = a.sample_nodes(clip="Run", t=0.5)          # (N, 4, 4) float32 world matrices
    >>> P = a.sample_positions(clip="Run", t=0.5)      # [(V, 3) float32] per drawn primitive
    >>> ch = marey.Chain.from_urdf("panda_arm.urdf", base="panda_link0", tip="panda_link8")
    >>> q, ok = ch.solve(ch.fk(ch.limits.mean(axis=1)))

Conventions are the library's: quaternions {x, y, z, w}; matrices act on column vectors
(W @ [x, y, z, 1]); seconds and radians. Arrays returned are new numpy arrays, except the
mesh streams (Primitive.positions, ...), which are read-only views into the asset that keep
it alive. Errors raise marey.Error subclasses carrying .file, .path, .line, .column and
.message; wrong shapes or dtypes raise ValueError naming the argument.

Lower-level pieces take and return arrays: euler_to_quat, quat_to_euler, quat_to_matrix,
quat_slerp; curve_eval, curve_tangents; skin (LBS/DQS over caller arrays, in place with
out=) and skin_order (a vertex order by joints, for faster skinning); deform, lattice_rest, ffd; weights (automatic skin weights); Asset.sample_pose (the
clip runtime); render and render_chrono (headless OpenGL ES, when built with marey-render).

Threads: an Asset or a Chain is used by one thread at a time (its methods keep scratch in
the object and hold the GIL); Chain.solve_many releases the GIL and solves on threads of
its own, and skin, deform, ffd, weights, load, save and render release it while the
library works. Different objects may be used from different threads.
"""
from __future__ import annotations

from collections import namedtuple

import numpy as np

from . import _marey
from ._marey import (curve_eval, curve_tangents, deform, euler_to_quat, quat_slerp, quat_to_euler,
                     quat_to_matrix, simd_level, skin, skin_order, version, weights)

__all__ = [
    "Asset", "Chain", "Node", "Clip", "Mesh", "Primitive", "Drawn", "LoadWarning", "load",
    "Error", "ArgumentError", "OutOfMemoryError", "FileError", "ParseError", "InvalidDataError",
    "UnsupportedError", "LimitError", "NotConvergedError", "UnreachableError",
    "BufferTooSmallError", "NoDeviceError", "GPUError",
    "euler_to_quat", "quat_to_euler", "quat_to_matrix", "quat_slerp", "skin", "skin_order", "deform",
    "curve_eval", "curve_tangents", "lattice_rest", "ffd", "weights", "render", "render_chrono",
    "simd_level", "version",
]


class Error(Exception):
    """A marey call failed. Attributes (None where unknown): result (the marey_result code),
    message (without the location), file, path (JSON/XML path inside the file), line,
    column (1-based) and byte_offset. str() gives `file:line:column: path: message`."""

    result = None
    message = None
    file = None
    path = None
    line = None
    column = None
    byte_offset = None


class ArgumentError(Error, ValueError):
    """MAREY_ERROR_INVALID_ARGUMENT."""


class OutOfMemoryError(Error, MemoryError):
    """MAREY_ERROR_OUT_OF_MEMORY: the allocator failed or the memory limit was hit."""


class FileError(Error, OSError):
    """MAREY_ERROR_IO: a file could not be opened, read or written."""


class ParseError(Error):
    """MAREY_ERROR_PARSE: the input is not well-formed (JSON, XML, BVH syntax)."""


class InvalidDataError(Error):
    """MAREY_ERROR_INVALID_DATA: well-formed but inconsistent (an index out of range, ...)."""


class UnsupportedError(Error):
    """MAREY_ERROR_UNSUPPORTED: valid input using a feature marey does not implement."""


class LimitError(Error):
    """MAREY_ERROR_LIMIT: a configured limit (size, count, depth) was exceeded."""


class NotConvergedError(Error):
    """MAREY_ERROR_NOT_CONVERGED."""


class UnreachableError(Error):
    """MAREY_ERROR_UNREACHABLE."""


class BufferTooSmallError(Error):
    """MAREY_ERROR_BUFFER_TOO_SMALL."""


class NoDeviceError(Error):
    """MAREY_ERROR_NO_DEVICE: no OpenGL/EGL device could be opened."""


class GPUError(Error):
    """MAREY_ERROR_GPU."""


# The order of marey_result in marey/core.h.
_marey._set_error_classes(Error, {
    1: ArgumentError, 2: OutOfMemoryError, 3: FileError, 4: ParseError, 5: InvalidDataError,
    6: UnsupportedError, 7: LimitError, 8: NotConvergedError, 9: UnreachableError,
    10: BufferTooSmallError, 11: NoDeviceError, 12: GPUError,
})

Node = namedtuple("Node", "index name parent mesh skin in_scene")
Node.__doc__ = "A node in file order: parent, mesh and skin are indices, -1 for none."
Clip = namedtuple("Clip", "index name duration")
Clip.__doc__ = "A clip: its name (or None) and duration in seconds."
Drawn = namedtuple("Drawn", "node mesh primitive skinned vertex_count")
Drawn.__doc__ = "A primitive drawn by a node of the default scene, in `marey sample` order."
LoadWarning = namedtuple("LoadWarning", "code path line message")
LoadWarning.__doc__ = "Something the loader repaired, ignored or approximated."

_MODES = ("points", "lines", "line_loop", "line_strip", "triangles", "triangle_strip", "triangle_fan")


class Primitive:
    """One primitive of a mesh. The streams are read-only float32 views into the asset
    (joints uint16, indices uint32), None when absent; they keep the asset alive."""

    __slots__ = ("_asset", "mesh", "index", "mode", "vertex_count", "index_count",
                 "influence_count", "target_count")

    def __init__(self, asset, mesh, index, info):
        self._asset = asset
        self.mesh, self.index = mesh, index
        mode, self.vertex_count, self.index_count, self.influence_count, self.target_count = info
        self.mode = _MODES[mode] if 0 <= mode < len(_MODES) else mode

    def _stream(self, which):
        return self._asset._primitive_array(self.mesh, self.index, which)

    positions = property(lambda self: self._stream("positions"), doc="(V, 3) float32")
    normals = property(lambda self: self._stream("normals"), doc="(V, 3) float32 or None")
    tangents = property(lambda self: self._stream("tangents"), doc="(V, 4) float32 or None")
    texcoords = property(lambda self: self._stream("texcoords"), doc="(V, 2) float32 or None")
    colors = property(lambda self: self._stream("colors"), doc="(V, 4) float32 or None")
    joints = property(lambda self: self._stream("joints"), doc="(V, K) uint16 skin joint slots or None")
    weights = property(lambda self: self._stream("weights"), doc="(V, K) float32 or None")
    indices = property(lambda self: self._stream("indices"), doc="(I,) uint32 or None")

    def __repr__(self):
        return "Primitive(mesh=%d, index=%d, mode=%r, vertex_count=%d)" % (
            self.mesh, self.index, self.mode, self.vertex_count)


class Mesh(namedtuple("Mesh", "index name primitives")):
    """A mesh: its name (or None) and its primitives."""


class Asset(_marey.Asset):
    """A loaded asset (glTF, GLB, BVH, OBJ or URDF): nodes, meshes, skins and clips.

    Made by marey.load(). The library's copy lives as long as this object or any view of
    its mesh data."""

    @property
    def nodes(self) -> list:
        """The nodes in file order, as Node(index, name, parent, mesh, skin, in_scene)."""
        return [Node(i, *n) for i, n in enumerate(self._node_info())]

    @property
    def clips(self) -> list:
        """The clips, as Clip(index, name, duration)."""
        return [Clip(i, *c) for i, c in enumerate(self._clip_info())]

    @property
    def meshes(self) -> list:
        """The meshes, as Mesh(index, name, primitives)."""
        return [Mesh(i, name, [Primitive(self, i, k, p) for k, p in enumerate(prims)])
                for i, (name, prims) in enumerate(self._mesh_info())]

    @property
    def drawn(self) -> list:
        """The primitives sample_positions returns, in its order, as
        Drawn(node, mesh, primitive, skinned, vertex_count)."""
        return [Drawn(*d) for d in self._drawn_info()]

    @property
    def warnings(self) -> list:
        """What the loader repaired or left out, as LoadWarning(code, path, line, message)."""
        return [LoadWarning(*w) for w in self._warnings()]

    def __repr__(self):
        info = self._mesh_info()
        return "<marey.Asset %s: %d nodes, %d meshes, %d clips>" % (
            self.format, len(self._node_info()), len(info), len(self._clip_info()))


class Chain(_marey.Chain):
    """A kinematic chain of a URDF robot: FK, Jacobian and IK (see Chain.from_urdf)."""

    def __repr__(self):
        return "<marey.Chain %d dof: %s>" % (self.dof, ", ".join(self.joint_names))


def lattice_rest(box_min, box_max, divisions=(2, 2, 2), basis="bernstein", degree=(0, 0, 0)):
    """The control points of an FFD lattice over the box [box_min, box_max] at rest (where
    the map is the identity): float32 (l + 1, m + 1, n + 1, 3) for `divisions` (l, m, n),
    indexed [i, j, k] along x, y, z. basis: 'bernstein' (Sederberg & Parry 1986) or
    'bspline' (clamped uniform B-splines of `degree` per axis, 0 = cubic). Move some
    points, then pass the array to ffd()."""
    return _marey._lattice_rest(box_min, box_max, tuple(divisions), basis, degree).transpose(2, 1, 0, 3)


def ffd(positions, control, box_min, box_max, basis="bernstein", degree=(0, 0, 0), outside="keep",
        out=None):
    """Free-form deformation of (V, 3) float32 positions by the lattice over the box
    [box_min, box_max] whose control points are `control` (l + 1, m + 1, n + 1, 3), as
    lattice_rest() returns them (that array, edited in place, is passed without a copy).
    outside: 'keep' leaves points outside the box, 'extrapolate' continues the end spans.
    Writes `out` in place when given (it may be `positions`)."""
    kji = np.asarray(control, dtype=np.float32).transpose(2, 1, 0, 3)
    if not kji.flags.c_contiguous:
        kji = np.ascontiguousarray(kji)
    return _marey._ffd(positions, kji, box_min, box_max, basis, degree, outside, out)


if hasattr(_marey, "render"):
    render = _marey.render
    render_chrono = _marey.render_chrono
else:
    def render(asset, clip=0, t=0.0, size=(640, 480), style="shaded", azimuth=30.0, elevation=15.0,
               skeleton=False):
        """Not available: this build of the package was made without marey-render."""
        raise UnsupportedError("marey.render: the package was built without marey-render")

    def render_chrono(asset, clip=0, count=6, t0=0.0, t1=None, spread=(0, 0, 0), size=(960, 360),
                      style="shaded", azimuth=30.0, elevation=15.0, skeleton=False):
        """Not available: this build of the package was made without marey-render."""
        raise UnsupportedError("marey.render_chrono: the package was built without marey-render")


def load(path) -> Asset:
    """Loads an asset by extension (.gltf, .glb, .bvh, .obj, .urdf).

    Raises FileError when the file cannot be read, ParseError or InvalidDataError (with
    .file, .path, .line, .column) when it is not a valid file."""
    return _marey._load(path, Asset)
