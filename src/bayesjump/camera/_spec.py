"""Frozen camera description and its trajectory-header form."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass

from bayesjump.camera._projection import focal_from_vfov, project, unproject
from bayesjump.errors import InputError
from bayesjump.trajectory import canonical_meta

__all__ = ["META_KEYS", "CameraSpec"]

#: Header keys written by :meth:`CameraSpec.to_meta` (``distortion`` is "k1 k2 k3").
META_KEYS = ("focal_px", "image_w_px", "image_h_px", "camera_height_m", "pitch_deg", "distortion")


@dataclass(frozen=True)
class CameraSpec:
    """A camera: intrinsics, height, pitch, radial distortion.

    Defaults are paper 001's phone: 1080 x 1920 portrait, vertical FOV 63 deg
    (``focal_px`` 1566.58), 1 m high, upright, no distortion.

    Attributes
    ----------
    focal_px
        Focal length in pixels.
    image_w_px, image_h_px
        Image size in pixels; principal point at the centre.
    camera_height_m
        Height of the camera centre above the floor.
    pitch_deg
        Pitch, positive = looking up.
    k1, k2, k3
        Brown–Conrady radial coefficients (see :func:`bayesjump.camera.distort`).
    """

    focal_px: float = float(focal_from_vfov(63.0, 1920))
    image_w_px: int = 1080
    image_h_px: int = 1920
    camera_height_m: float = 1.0
    pitch_deg: float = 0.0
    k1: float = 0.0
    k2: float = 0.0
    k3: float = 0.0

    @classmethod
    def from_vfov(
        cls,
        vfov_deg: float = 63.0,
        image_w_px: int = 1080,
        image_h_px: int = 1920,
        **kwargs,
    ) -> CameraSpec:
        """A camera from its vertical field of view (other fields as keywords)."""
        focal = float(focal_from_vfov(vfov_deg, image_h_px))
        return cls(focal_px=focal, image_w_px=image_w_px, image_h_px=image_h_px, **kwargs)

    @property
    def distortion(self) -> tuple[float, float, float]:
        """``(k1, k2, k3)``."""
        return (self.k1, self.k2, self.k3)

    def _kwargs(self) -> dict:
        d = asdict(self)
        return d

    def project(self, X_m, Y_m, Z_m):
        """:func:`bayesjump.camera.project` with this camera."""
        return project(X_m, Y_m, Z_m, **self._kwargs())

    def unproject(self, x_px, y_px, Z_m):
        """:func:`bayesjump.camera.unproject` with this camera."""
        return unproject(x_px, y_px, Z_m, **self._kwargs())

    def to_meta(self) -> dict[str, str]:
        """Trajectory-header entries (``# key: value``), exact round trip via repr."""
        return {
            "focal_px": repr(float(self.focal_px)),
            "image_w_px": str(int(self.image_w_px)),
            "image_h_px": str(int(self.image_h_px)),
            "camera_height_m": repr(float(self.camera_height_m)),
            "pitch_deg": repr(float(self.pitch_deg)),
            "distortion": " ".join(repr(float(k)) for k in self.distortion),
        }

    @classmethod
    def from_meta(cls, meta: Mapping[str, str], *, source: str | None = None) -> CameraSpec:
        """Read a camera back from trajectory metadata.

        ``focal_px`` may be replaced by ``vfov_deg``; ``distortion`` holds one number
        (k1 = k2 = k3, paper 001's delta) or three; missing optional keys take the
        defaults (upright, no distortion).

        Raises
        ------
        InputError
            No focal length or image size, or a value that is not a number.
        """
        where = source or "trajectory header"
        meta = canonical_meta(meta)  # older names of the image size too

        def num(key: str) -> float:
            text = str(meta[key]).strip()
            try:
                v = float(text)
            except ValueError:
                raise InputError(
                    f"header entry {key!r} holds {text[:40]!r}, which is not a number", path=where
                ) from None
            if not math.isfinite(v):
                raise InputError(f"header entry {key!r} is not finite", path=where)
            return v

        for key in ("image_w_px", "image_h_px"):
            if key not in meta:
                raise InputError(
                    f"header has no {key!r}; add '# {key}: N' (image size in pixels)", path=where
                )
        w, h = num("image_w_px"), num("image_h_px")
        if "focal_px" in meta:
            focal = num("focal_px")
        elif "vfov_deg" in meta:
            focal = float(focal_from_vfov(num("vfov_deg"), h))
        else:
            raise InputError(
                "header has neither 'focal_px' nor 'vfov_deg'; add '# focal_px: F'", path=where
            )
        ks = (0.0, 0.0, 0.0)
        if "distortion" in meta and str(meta["distortion"]).strip():
            parts = str(meta["distortion"]).replace(",", " ").split()
            try:
                vals = [float(p) for p in parts]
            except ValueError:
                raise InputError(
                    f"header entry 'distortion' holds {meta['distortion']!r}; expected one "
                    "number (k1 = k2 = k3) or three (k1 k2 k3)",
                    path=where,
                ) from None
            if len(vals) == 1:
                ks = (vals[0],) * 3
            elif len(vals) == 3:
                ks = tuple(vals)
            else:
                raise InputError(
                    f"header entry 'distortion' has {len(vals)} numbers; expected 1 or 3",
                    path=where,
                )
        return cls(
            focal_px=focal,
            image_w_px=round(w),
            image_h_px=round(h),
            camera_height_m=num("camera_height_m") if "camera_height_m" in meta else 1.0,
            pitch_deg=num("pitch_deg") if "pitch_deg" in meta else 0.0,
            k1=ks[0],
            k2=ks[1],
            k3=ks[2],
        )
