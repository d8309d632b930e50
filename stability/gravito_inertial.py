"""Gravito-inertial regions: where the CoM may be when it accelerates (docs/math.md §14).

A body of mass m whose CoM accelerates with ``a`` (world frame, m/s^2) and whose angular momentum
about the CoM does not change needs contact forces that balance ``m (g_vec - a)`` applied at the
CoM, ``g_vec = (0, 0, -GRAVITY)``. The feasible CoM set is then a prism whose generators point
along the apparent down ``d = (g_vec - a) / |g_vec - a|`` instead of the vertical. A rotation
``Rot`` with ``Rot d = -e`` turns this into the static problem of the rotated contacts (the
cones rotate with their normals, ``mu`` is unchanged), so every region method applies as it is;
the prism's cross-section found there is mapped back exactly (a polygon goes to a polygon).

What a caller gets is a ``GravitoInertialRegion``: the cross-section in the rotated frame and
the map back to the world. Its ``at_height(z)`` is the world-horizontal region of CoM positions
``(x, y)`` at CoM height ``z`` (a sheared copy of the cross-section: ``(z - z_ref) d~ / d^z``
moves it, so the CoM height matters), and ``contains`` / ``margin`` test CoMs (n, 3) at their
own heights. The dispatcher (``stability.feasible_region``) computes the cross-section; this
module holds only the geometry.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from stability import geometry as polygon
from stability.cones import FloatArray
from stability.contact import Contact
from stability.equilibrium import GRAVITY
from stability.errors import InputError
from stability.io import real, real_array
from stability.region import FeasibleRegion

#: Largest accepted |acceleration| (m/s^2): beyond 100 g the lumped-body model is not the question.
MAX_ACCELERATION = 100.0 * GRAVITY
#: Smallest accepted ``-d^z`` (the cosine of the apparent down's tilt from the vertical): the cut
#: by a horizontal plane stretches the cross-section by ``1 / -d^z``.
MIN_VERTICAL = 1e-3


def as_acceleration(acceleration: ArrayLike) -> FloatArray:
    """The CoM acceleration as a (3,) array (m/s^2; 2 numbers are a horizontal one); an
    ``InputError`` naming ``acceleration`` when it is not 2 or 3 finite numbers."""
    a = real_array(acceleration, "acceleration").reshape(-1)
    if a.shape == (2,):
        a = np.array([a[0], a[1], 0.0])
    if a.shape != (3,):
        raise InputError(f"acceleration: expected 2 or 3 numbers (m/s^2), got {a.size}")
    return a


def apparent_down(acceleration: ArrayLike, gravity: float = GRAVITY) -> tuple[FloatArray, float]:
    """The unit apparent down ``d = (g_vec - a) / |g_vec - a|`` and ``|g_vec - a|`` (m/s^2).

    ``acceleration``: the CoM acceleration, a 3-vector (m/s^2, world frame) or a 2-vector
    (horizontal, ``a^z = 0``). ``InputError`` when it is not finite, exceeds
    ``MAX_ACCELERATION``, or points the apparent down within ``MIN_VERTICAL`` of the horizontal
    or upwards (the CoM falling faster than gravity: no pushing contact can hold it).
    """
    a = as_acceleration(acceleration)
    g = real(gravity, "gravity", positive=True)
    if float(np.linalg.norm(a)) > MAX_ACCELERATION:
        raise InputError(
            f"acceleration: |a| = {np.linalg.norm(a):.4g} m/s^2 exceeds {MAX_ACCELERATION:g}"
        )
    load = np.array([0.0, 0.0, -g]) - a
    size = float(np.linalg.norm(load))
    d = load / size
    if -d[2] < MIN_VERTICAL:
        raise InputError(
            f"acceleration: {a.tolist()} m/s^2 tilts the gravito-inertial load g_vec - a to "
            f"{math.degrees(math.acos(max(-1.0, min(1.0, -d[2])))):.1f} deg from the vertical "
            "(the CoM must not fall faster than gravity: a_z > -g, and the load must point down)"
        )
    return d, size


def rotation_to_vertical(d: ArrayLike) -> FloatArray:
    """The rotation ``Rot`` (3x3) with ``Rot d = -e``: the smallest one (Rodrigues, about
    ``d x (-e)``), so the rotated horizontal axes stay close to the world's; the identity when
    ``d = -e`` (a half turn about x when ``d = e``)."""
    u = np.asarray(d, dtype=float).reshape(3)
    u = u / np.linalg.norm(u)
    target = np.array([0.0, 0.0, -1.0])
    axis = np.cross(u, target)
    s = float(np.linalg.norm(axis))
    c = float(u @ target)
    if s < 1e-15:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    k = axis / s
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + s * kx + (1.0 - c) * (kx @ kx)


def zmp_shift(com_height: float, acceleration: ArrayLike, gravity: float = GRAVITY) -> float:
    """``h |a~| / (g + a^z)`` (m): how far the CoM's acceleration moves the point where the line
    through the CoM along the apparent down meets the ground plane ``h`` below it (the ZMP on
    flat ground); the shear of the gravito-inertial region against the static one."""
    d, _ = apparent_down(acceleration, gravity)
    return float(abs(com_height) * math.hypot(d[0], d[1]) / -d[2])


def zmp_shifts(com_height: float, accelerations: ArrayLike, gravity: float = GRAVITY) -> FloatArray:
    """``zmp_shift(com_height, a)`` (m) of each acceleration (n, 3) (m/s^2), vectorised; the
    same ``InputError`` as ``apparent_down`` names the first acceleration it refuses."""
    a = real_array(accelerations, "accelerations").reshape(-1, 3)
    g = real(gravity, "gravity", positive=True)
    big = np.linalg.norm(a, axis=1) > MAX_ACCELERATION
    load = np.column_stack((-a[:, 0], -a[:, 1], -g - a[:, 2]))
    with np.errstate(divide="ignore", invalid="ignore"):
        d = load / np.linalg.norm(load, axis=1)[:, None]
    bad = big | ~(-d[:, 2] >= MIN_VERTICAL)
    if bad.any():
        apparent_down(a[int(np.argmax(bad))], g)  # raises, with its message
    return np.asarray(abs(com_height) * np.hypot(d[:, 0], d[:, 1]) / -d[:, 2])


@dataclass(frozen=True)
class GravitoInertialRegion:
    """The feasible CoM set of contacts holding ``m (g_vec - a)``: a prism along ``direction``.

    Attributes:
        section: the prism's cross-section as computed on the rotated contacts: a
            ``FeasibleRegion`` in the rotated frame's horizontal plane, coordinates relative
            to ``pivot`` (metres).
        rotation: ``Rot`` (3x3), ``Rot direction = -e``; rotated point ``y = Rot (x - pivot)``.
        pivot: (3,) world point the rotation is taken about (the contacts' centroid).
        acceleration: (3,) the CoM acceleration (m/s^2, world frame).
        gravity: m/s^2.
    """

    section: FeasibleRegion
    rotation: FloatArray
    pivot: FloatArray
    acceleration: FloatArray
    gravity: float = GRAVITY

    @property
    def direction(self) -> FloatArray:
        """The apparent down ``d`` (unit, world frame): the prism's generators."""
        return np.asarray(-self.rotation[2], dtype=float)

    @property
    def load(self) -> float:
        """``|g_vec - a|`` (m/s^2): forces scaled by the weight are in units of ``m`` times it."""
        return float(np.linalg.norm(np.array([0.0, 0.0, -self.gravity]) - self.acceleration))

    @property
    def is_empty(self) -> bool:
        return self.section.is_empty

    def _cut_map(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(A, b0, s)``: the horizontal cut at height z is ``x~ = A y + b0 + z s`` for ``y``
        in the section (rotated-frame xy, relative to the pivot)."""
        m = self.rotation.T  # world = pivot + m @ (y1, y2, t)
        mz = m[2, 2]
        a = m[:2, :2] - np.outer(m[:2, 2], m[2, :2]) / mz
        s = m[:2, 2] / mz  # = d~ / d^z
        b0 = self.pivot[:2] - s * self.pivot[2]
        return a, b0, s

    def at_height(self, com_height: float) -> FeasibleRegion:
        """The world-horizontal region of CoM ``(x, y)`` at CoM height ``com_height`` (m):
        the exact affine image of the cross-section (vertices map to vertices); its tolerance
        is the section's times the map's stretch ``1 / -d^z``."""
        z = real(com_height, "com_height")
        a, b0, s = self._cut_map()
        stretch = float(np.linalg.norm(a, 2))

        def to_world(v: FloatArray | None) -> FloatArray | None:
            if v is None:
                return None
            w = np.asarray(v, dtype=float).reshape(-1, 2) @ a.T + (b0 + z * s)
            if np.linalg.det(a) < 0 and len(w) >= 3:
                w = w[::-1].copy()
            return w

        sec = self.section
        verts = to_world(sec.vertices)
        assert verts is not None
        return FeasibleRegion(
            verts,
            f"{sec.method}+gravito-inertial",
            sec.tolerance * stretch,
            sec.seconds,
            outer_vertices=to_world(sec.outer_vertices),
            edges=sec.edges,
            notes=sec.notes,
        )

    def reference_points(self, coms: ArrayLike, com_height: float = 0.0) -> FloatArray:
        """Where the lines through ``coms`` (n, 3) along the apparent down cross the plane
        ``z = com_height``: ``x~ - (z - com_height) d~ / d^z`` (n, 2). A CoM is feasible iff its
        reference point lies in ``at_height(com_height)``."""
        c = _coms(coms)
        _, _, s = self._cut_map()
        return c[:, :2] - (c[:, 2:3] - com_height) * s

    def margin(self, coms: ArrayLike) -> FloatArray:
        """Signed world-horizontal distance (m, positive inside) of each CoM (n, 3) or (3,) to
        the boundary of the region at its own height; ``-inf`` for an empty region."""
        c = _coms(coms)
        if self.is_empty:
            out = np.full(len(c), -np.inf)
        else:
            ref = self.at_height(0.0).vertices
            out = polygon.signed_distance(ref, self.reference_points(c, 0.0))
        return out[0] if np.ndim(coms) == 1 else out

    def contains(self, coms: ArrayLike, tol: float = 0.0) -> polygon.BoolArray:
        """Whether each CoM (n, 3) or (3,) lies in the region at its own height (grown by
        ``tol`` metres along the edge normals)."""
        c = _coms(coms)
        t = real(tol, "tol", nonnegative=True)
        if self.is_empty:
            out = np.zeros(len(c), dtype=bool)
        else:
            out = polygon.contains(self.at_height(0.0).vertices, self.reference_points(c), t)
        return out[0] if np.ndim(coms) == 1 else out


def rotated_contacts(
    contacts: Sequence[Contact], rotation: FloatArray, pivot: FloatArray
) -> list[Contact]:
    """The contacts in the rotated frame: positions ``Rot (x_i - pivot)``, normals ``Rot n_i``,
    the same ``mu`` and names (a Coulomb cone is its normal and ``mu``, docs/math.md §14);
    force limits ``A f <= b`` become ``A Rot^T f' <= b`` (forces rotate with the frame)."""
    out = []
    for c in contacts:
        p = rotation @ (np.asarray(c.position, dtype=float) - pivot)
        n = rotation @ np.asarray(c.normal, dtype=float)
        fl = None if c.force_limits is None else c.force_limits.rotated(rotation)
        out.append(Contact(p, n / np.linalg.norm(n), c.mu, name=c.name, force_limits=fl))
    return out


def _coms(coms: ArrayLike) -> FloatArray:
    c = real_array(coms, "coms")
    if c.shape == (3,):
        return c.reshape(1, 3)
    if c.ndim != 2 or c.shape[1] != 3:
        raise InputError(f"coms: expected shape (n, 3) or (3,), got {c.shape}")
    return c


__all__ = [
    "MAX_ACCELERATION",
    "MIN_VERTICAL",
    "GravitoInertialRegion",
    "apparent_down",
    "as_acceleration",
    "rotated_contacts",
    "rotation_to_vertical",
    "zmp_shift",
    "zmp_shifts",
]
