"""Choice of colloidal interactions (SPEC §2): xDLVO = van der Waals + double layer +
Lewis acid–base, DLVO = van der Waals + double layer; optional steric power law.

Every family is held constant below the closest approach and can be scaled per pair
kind (particle–particle ``pp``, particle–wall ``pw``).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

from ._validate import finite

FAMILIES = ("vdw", "edl", "ab", "steric")
_CORE_NAME = {"vdw": "vdw", "edl": "edl", "ab": "acid_base", "steric": "steric"}
FORMS = ("derjaguin", "full")
INTEGRATIONS = ("derjaguin", "surface_element")


def _family_names(families: Iterable[str]) -> list[str]:
    out = []
    for f in families:
        if f not in FAMILIES:
            raise ValueError(f"unknown interaction family {f!r}: valid are {', '.join(FAMILIES)}")
        out.append(f)
    return out


class XDLVO:
    """Extended DLVO interactions.

    Parameters (SI):
        closest_approach: D_min, m (0.158 nm default; 0.4 nm in study 1).
        hamaker_pp, hamaker_pw: Hamaker constants, J (default: Lifshitz from the materials).
        hamaker_form: "derjaguin" or "full" (Hamaker's exact sphere forms).
        decay_length: acid–base decay length λ, m (default: λ(T), SPEC §3).
        scale_pp, scale_pw: factor on every family per pair kind.
        family_scale: {"ab": (pp, pw), ...} further factors per family.
        steric: (strength J, sigma m, exponent) switches on the steric family.
        families: override of the family list.
        integration: "derjaguin" (the study's forms) or "surface_element": the double
            layer and acid–base by surface element integration over the spheres' true
            curvature, van der Waals in Hamaker's exact sphere forms (steric stays in its
            Derjaguin form). They differ where the decay length is not small against the
            radius (κa of a few).
    """

    default_families: tuple[str, ...] = ("vdw", "edl", "ab")

    def __init__(
        self,
        *,
        closest_approach: float = 0.158e-9,
        hamaker_pp: float | None = None,
        hamaker_pw: float | None = None,
        hamaker_form: str = "derjaguin",
        decay_length: float | None = None,
        scale_pp: float = 1.0,
        scale_pw: float = 1.0,
        family_scale: Mapping[str, tuple[float, float]] | None = None,
        steric: tuple[float, float, float] | None = None,
        families: Iterable[str] | None = None,
        integration: str = "derjaguin",
    ) -> None:
        if integration not in INTEGRATIONS:
            raise ValueError(f"integration {integration!r}: valid are {', '.join(INTEGRATIONS)}")
        self.integration = integration
        fams = _family_names(self.default_families if families is None else families)
        if not fams:
            raise ValueError("families must name at least one of " + ", ".join(FAMILIES))
        if steric is not None and "steric" not in fams:
            fams.append("steric")
        if hamaker_form not in FORMS:
            raise ValueError(f"hamaker_form {hamaker_form!r}: valid are {', '.join(FORMS)}")
        if not finite("closest_approach", closest_approach, "m") > 0:
            raise ValueError(
                f"closest_approach = {closest_approach} m is out of range: valid is > 0 m"
            )
        self.families = tuple(fams)
        self.closest_approach = finite("closest_approach", closest_approach, "m")
        self.hamaker_pp = None if hamaker_pp is None else finite("hamaker_pp", hamaker_pp, "J")
        self.hamaker_pw = None if hamaker_pw is None else finite("hamaker_pw", hamaker_pw, "J")
        self.hamaker_form = hamaker_form
        self.decay_length = (
            None if decay_length is None else finite("decay_length", decay_length, "m")
        )
        self.scale_pp = finite("scale_pp", scale_pp, "1")
        self.scale_pw = finite("scale_pw", scale_pw, "1")
        self.family_scale = {
            k: (
                finite(f"family_scale[{k}].pp", v[0], "1"),
                finite(f"family_scale[{k}].pw", v[1], "1"),
            )
            for k, v in (family_scale or {}).items()
        }
        _family_names(self.family_scale)
        self.steric = steric

    def to_config(self) -> dict[str, Any]:
        """The specification as the Rust core reads it."""
        cfg: dict[str, Any] = {
            "families": [_CORE_NAME[f] for f in self.families],
            "closest_approach": self.closest_approach,
            "hamaker_form": self.hamaker_form,
            "hamaker_pp": self.hamaker_pp,
            "hamaker_pw": self.hamaker_pw,
            "decay_length": self.decay_length,
            "scale_pp": self.scale_pp,
            "scale_pw": self.scale_pw,
            "family_scale": {
                _CORE_NAME[k]: {"pp": v[0], "pw": v[1]} for k, v in self.family_scale.items()
            },
            "steric": None,
        }
        if self.integration != "derjaguin":
            cfg["integration"] = self.integration
        if self.steric is not None:
            strength, sigma, exponent = self.steric
            cfg["steric"] = {
                "strength": finite("steric strength", strength, "J"),
                "sigma": finite("steric sigma", sigma, "m"),
                "exponent": finite("steric exponent", exponent, "1"),
            }
        return cfg

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(families={self.families}, "
            f"closest_approach={self.closest_approach * 1e9:.4g} nm, scale_pp={self.scale_pp:g}, "
            f"scale_pw={self.scale_pw:g})"
        )


class DLVO(XDLVO):
    """Classical DLVO: van der Waals + electric double layer."""

    default_families = ("vdw", "edl")
