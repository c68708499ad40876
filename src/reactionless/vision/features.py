"""Image features of one camera looking at its planar target: which, named how, scaled how.

Features (DESIGN.md section 3; paper Section III-A, eq. 4), in pixel units:

- ``FeatureSpec()`` (3 per camera): ``s = [u_g, v_g, a]`` with the centroid
  ``(u_g, v_g) = (f_x x_g + c_x, f_y y_g + c_y)`` [px] and the area ``a = m00 = f_x f_y a_n``
  [px^2] of the projected target polygon;
- ``FeatureSpec(orientation=True)`` (4 per camera): the same plus the orientation ``alpha``
  [rad] of the projected target (``moments.orientation``), measured in pixels;
- ``FeatureSpec(corner=i)`` (5 per camera): centroid and area plus corner ``i`` of the target,
  ``(u_i, v_i)`` [px]; ``FeatureSpec(i, orientation=True)`` (6): all of them, in the order
  ``[u_g, v_g, a, alpha, u_i, v_i]``.

A camera's list in a scenario file (``features = ["centroid", "area", "orientation"]``) maps to a
spec by ``FeatureSpec.from_kinds``; a plan file's names back to specs by ``specs_from_names``.
``alpha`` is defined modulo ``pi``; ``observe(..., alpha_ref=...)`` returns the representative
nearest a reference, which the callers carry along a motion (the previous value) so that it
never jumps at the ``+-pi/2`` ambiguity.

``observe`` and the fused ``Views.observe`` (``views.py``) project the targets and compute the
features and their interaction matrices ``L`` (m x 6, Chaumette 2004): ``d s / dt = L [v; w]``
for the camera twist in the LOCAL (camera) frame.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from reactionless.errors import VisionError

__all__ = [
    "FEATURE_KINDS",
    "VALID_FEATURE_LISTS",
    "FeatureSpec",
    "feature_scale",
    "feature_slices",
    "specs_from_names",
]

#: The kinds a camera's feature list is made of, in the order of its feature vector.
FEATURE_KINDS = ("centroid", "area", "orientation", "corner")
#: The feature lists a camera may have (``[[cameras]] features`` in a scenario file).
VALID_FEATURE_LISTS = (
    ("centroid", "area"),
    ("centroid", "area", "corner"),
    ("centroid", "area", "orientation"),
    ("centroid", "area", "orientation", "corner"),
)


@dataclass(frozen=True)
class FeatureSpec:
    """Which features one camera contributes, in this order:

    ``[xg, yg, a]`` (centroid [px], area [px^2]), then ``alpha`` [rad] with ``orientation``,
    then ``[p_i.x, p_i.y]`` [px] with ``corner = i``: 3, 4, 5 or 6 features.

    Attributes:
        corner: ``None``, or an index ``i`` into the target's corners.
        orientation: include the orientation ``alpha`` of the target's image.

    Raises:
        VisionError: ``corner`` not ``None`` nor a non-negative integer; ``orientation`` not a
            boolean.
    """

    corner: int | None = None
    orientation: bool = False

    def __post_init__(self) -> None:
        c = self.corner
        if c is not None:
            if isinstance(c, bool) or not isinstance(c, int | np.integer) or c < 0:
                raise VisionError(f"feature corner must be None or an index >= 0, got {c!r}")
            object.__setattr__(self, "corner", int(c))
        if not isinstance(self.orientation, bool | np.bool_):
            raise VisionError(f"feature orientation must be a boolean, got {self.orientation!r}")
        object.__setattr__(self, "orientation", bool(self.orientation))

    @classmethod
    def from_kinds(cls, kinds: Sequence[str], corner: int | None = None) -> FeatureSpec:
        """The spec of a feature list such as ``["centroid", "area", "orientation"]``.

        ``kinds`` must be one of :data:`VALID_FEATURE_LISTS` (any order); ``corner`` is the
        corner index used when ``"corner"`` is listed (default 0) and must be ``None`` otherwise.

        Raises:
            VisionError: an unknown, repeated or missing kind, or a corner without ``"corner"``.
        """
        ks = list(kinds)
        valid = " | ".join("[" + ", ".join(f'"{k}"' for k in v) + "]" for v in VALID_FEATURE_LISTS)
        if not all(isinstance(k, str) for k in ks) or sorted(ks, key=_kind_rank) not in [
            list(v) for v in VALID_FEATURE_LISTS
        ]:
            raise VisionError(f"feature list {ks!r} is not one of {valid}")
        if "corner" in ks:
            return cls(0 if corner is None else corner, "orientation" in ks)
        if corner is not None:
            raise VisionError(f"feature corner {corner!r} given but 'corner' is not in {ks!r}")
        return cls(None, "orientation" in ks)

    @property
    def kinds(self) -> list[str]:
        """The feature list, e.g. ``["centroid", "area", "orientation", "corner"]``."""
        ks = ["centroid", "area"]
        if self.orientation:
            ks.append("orientation")
        if self.corner is not None:
            ks.append("corner")
        return ks

    @property
    def size(self) -> int:
        """Number of features of the camera: 3, 4, 5 or 6."""
        return 3 + int(self.orientation) + (0 if self.corner is None else 2)

    @property
    def alpha_index(self) -> int | None:
        """Index of ``alpha`` within the camera's block (3), or ``None``."""
        return 3 if self.orientation else None

    @property
    def corner_index(self) -> int | None:
        """Index of ``p_i.x`` within the camera's block (3 or 4), or ``None``."""
        return None if self.corner is None else 3 + int(self.orientation)

    def names(self, camera_name: str) -> list[str]:
        """Feature names in order, e.g. ``["cam1.xg", "cam1.yg", "cam1.a", "cam1.alpha",
        "cam1.p0.x", "cam1.p0.y"]`` (the plan file's ``feature_names``, DESIGN.md section 6)."""
        names = [f"{camera_name}.xg", f"{camera_name}.yg", f"{camera_name}.a"]
        if self.orientation:
            names.append(f"{camera_name}.alpha")
        if self.corner is not None:
            names += [f"{camera_name}.p{self.corner}.x", f"{camera_name}.p{self.corner}.y"]
        return names


def _kind_rank(kind: str) -> int:
    return FEATURE_KINDS.index(kind) if kind in FEATURE_KINDS else len(FEATURE_KINDS)


def specs_from_names(names: Sequence[str], camera_names: Sequence[str]) -> list[FeatureSpec]:
    """The per-camera specs whose names, stacked over ``camera_names``, are ``names``.

    This reads a plan file's ``feature_names`` back (files written before per-camera feature
    lists existed have only their names).

    Raises:
        VisionError: ``names`` is not such a stack.
    """
    names = list(names)
    specs = []
    pos = 0
    for cam in camera_names:
        block = names[pos : pos + 6]
        orientation = len(block) > 3 and block[3] == f"{cam}.alpha"
        i = 3 + int(orientation)
        corner = None
        if len(block) > i + 1 and block[i].startswith(f"{cam}.p") and block[i].endswith(".x"):
            digits = block[i][len(cam) + 2 : -2]
            if digits.isdigit():
                corner = int(digits)
        spec = FeatureSpec(corner, orientation)
        if block[: spec.size] != spec.names(cam):
            raise VisionError(
                f"feature names {block[: spec.size]} do not describe camera {cam!r}'s features"
            )
        specs.append(spec)
        pos += spec.size
    if pos != len(names):
        raise VisionError(f"{len(names) - pos} feature name(s) left over after the cameras")
    return specs


def feature_slices(specs: Sequence[FeatureSpec]) -> list[slice]:
    """Slice of the stacked feature vector belonging to each camera."""
    out, pos = [], 0
    for sp in specs:
        out.append(slice(pos, pos + sp.size))
        pos += sp.size
    return out


def feature_scale(desired: np.ndarray, specs: int | Sequence[FeatureSpec]) -> np.ndarray:
    """Per-feature scale ``S`` of the *scaled feature units* in which distances are taken
    (DESIGN section 5), so that one scaled unit is about one pixel of image motion:

    - 1 for centroid and corner coordinates [px];
    - ``1 / (2 sqrt(a_d))`` [1/px] for each camera's area (a square of side ``l`` changes its
      area by ``2 l dl``);
    - ``sqrt(a_d) / 2`` [px/rad] for each camera's orientation: turning the image by ``d alpha``
      moves the mid-points of a square's sides (half a side ``sqrt(a_d)/2`` from the centroid)
      by ``sqrt(a_d)/2 d alpha`` [px].

    ``desired`` is the stacked feature vector; ``specs`` the cameras' specs, or (the historical
    form) the number of cameras sharing one spec without orientation (equal blocks
    ``[xg, yg, a(, x, y)]``). ``a_d`` is that camera's desired area, floored at 1e-12 px^2."""
    desired = np.asarray(desired, dtype=float)
    S = np.ones(desired.shape[0])
    if isinstance(specs, int | np.integer):
        k = desired.shape[0] // int(specs)
        starts = [c * k for c in range(int(specs))]
        alphas: list[int | None] = [None] * int(specs)
    else:
        starts = [sl.start for sl in feature_slices(specs)]
        alphas = [sp.alpha_index for sp in specs]
    for start, ia in zip(starts, alphas, strict=True):
        root_a = np.sqrt(max(float(desired[start + 2]), 1e-12))
        S[start + 2] = 1.0 / (2.0 * root_a)
        if ia is not None:
            S[start + ia] = 0.5 * root_a
    return S
