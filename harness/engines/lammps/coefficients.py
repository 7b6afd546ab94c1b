"""What LAMMPS 29 Sep 2021 (Debian 20220106) can express of a case, and with which
coefficients: the keywords of a ``pair_coeff I J ...`` of ``pair_style granular`` or of a
``fix ID GROUP wall/gran granular ... PLANE LO NULL``, for the LAMMPS input writer
(harness) and for anyone checking it. The reference's lammps dialect computes what LAMMPS
computes with these coefficients (refmodel.contact.dialect; tests/refmodel/contact/test_dialect.py
runs LAMMPS itself against it).

- Hertz: ``hertz KN C damping tsuji tangential mindlin KT XGT MU`` (``linear_nohistory
  XGT MU`` for tangential no_history) with KN = 4/3 Y*, KT = 8 G*, XGT = 2 sqrt(G*/Y*)
  (refmodel.contact.hertz_lammps) and C from refmodel.contact.lammps_damping
  (``damping velocity`` with 0 for e = 1).
- Hooke: LIGGGHTS' stiffness kn = 16/15 sqrt(R*) Y* (15 m* v_c^2 / (16 sqrt(R*) Y*))^(1/5)
  and damping gamma_n = sqrt(4 m* kn ln^2 e / (ln^2 e + pi^2)) depend on each contact's
  R* and m*, LAMMPS' ``hooke KN GAMMA damping velocity`` takes one KN and one gamma_n per
  type pair (damp_normal = 1, pair_granular.cpp:364; tsuji's sqrt(m* KN) cannot carry
  kn's m*^(1/5)). They are equal where every particle of a type has one radius and one
  mass: then each type pair (and each particle type on a wall) has one R* and m*, and
  ``hooke KN GAMMA damping velocity tangential linear_history KN 1 MU`` (kt = kn, gamma_t
  = 1 * gamma_n) is LIGGGHTS' hooke bit for bit. Otherwise LAMMPS cannot express it
  (:func:`lammps_unsupported`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from refmodel.case.model import Case
from refmodel.case.scene import Scene, build_scene
from refmodel.case.tables import OnOffField
from refmodel.contact import hertz_lammps, hooke, lammps_damping


@dataclass(frozen=True)
class GranularCoefficients:
    """One contact model of ``pair_style granular`` / ``fix wall/gran granular``: the
    normal model and KN (N/m^2 for hertz, N/m for hooke), the damping model and its
    coefficient (tsuji: C; velocity: gamma_n in N s/m), the tangential model, KT (as KN)
    and XGT (gamma_t / gamma_n), and MU."""

    normal: str
    kn: float
    damping: str
    damping_coefficient: float
    tangential: str
    kt: float
    xgt: float
    mu: float

    def words(self) -> list[str]:
        """The keywords in LAMMPS' syntax: the names from this module's tables, the
        numbers as ``repr`` of Python floats (exact, and never NumPy's ``np.float64(...)``)."""

        def num(value: float) -> str:
            return repr(float(value))

        tangential = [num(self.xgt), num(self.mu)]
        if self.tangential != "linear_nohistory":  # it takes no stiffness
            tangential.insert(0, num(self.kt))
        return [
            self.normal,
            num(self.kn),
            num(self.damping_coefficient),
            "damping",
            self.damping,
            "tangential",
            self.tangential,
            *tangential,
        ]


#: LAMMPS' tangential model for the kit's (by its ``mechanics`` name) with each normal model
_TANGENTIAL = {
    "history": {"hertz": "mindlin", "hooke": "linear_history"},
    "no_history": {"hertz": "linear_nohistory", "hooke": "linear_nohistory"},
}

#: the settings LAMMPS cannot follow, and why
_SETTINGS: tuple[tuple[OnOffField, str, str], ...] = (
    (
        "heating_tangential_history",
        "heating_tangential_history",
        "LAMMPS has no frictional heating",
    ),
    ("change_particle_mass", "changeParticleMass", "the wear changes the particles' mass"),
    ("change_particle_size", "changeParticleSize", "the wear changes the particles' size"),
)


def _type_size(scene: Scene, t: int) -> tuple[float, float]:
    """The radius (m) and mass (kg) of the particles of 0-based type ``t`` (one each:
    :func:`lammps_unsupported`); 1 and 1 for a type without particles (a wall's material:
    LAMMPS wants coefficients for every type pair, and no contact uses these)."""
    p = scene.particles
    of = (p.type == t).nonzero()[0]
    return (float(p.radius[of[0]]), float(p.mass[of[0]])) if len(of) else (1.0, 1.0)


def _hertz(scene: Scene, ti: int, tj: int, wall: bool, tangential: str) -> GranularCoefficients:
    t = scene.tables
    kn, kt, xgt = hertz_lammps.coefficients(float(t.youngs_eff[ti, tj]), float(t.shear_eff[ti, tj]))
    damping, c = lammps_damping.damping_keyword(float(t.beta_eff[ti, tj]), wall)
    return GranularCoefficients(
        "hertz", kn, damping, c, tangential, kt, xgt, float(t.friction[ti, tj])
    )


def _hooke(scene: Scene, ti: int, tj: int, wall: bool, tangential: str) -> GranularCoefficients:
    t = scene.tables
    ri, mi = _type_size(scene, ti)
    if wall:  # a wall is a partner of infinite radius and mass
        reff, meff = ri, mi
    else:
        rj, mj = _type_size(scene, tj)
        reff, meff = ri * rj / (ri + rj), mi * mj / (mi + mj)
    one = np.ones(1)
    law = hooke.hooke(
        np.zeros(1),
        np.zeros(1),
        reff * one,
        meff * one,
        float(t.youngs_eff[ti, tj]) * one,
        float(t.restitution_log[ti, tj]) * one,
        t.characteristic_velocity,
    )
    kn, gamman = float(law.kn[0]), float(law.gamman[0])
    mu = float(t.friction[ti, tj])
    return GranularCoefficients("hooke", kn, "velocity", gamman, tangential, kn, 1.0, mu)


#: the coefficients of each normal model (by name): (scene, ti, tj, wall, tangential)
_NORMAL = {"hertz": _hertz, "hooke": _hooke}
#: the normal models whose constants depend on each contact's R* and m*
_PER_CONTACT = {"hertz": False, "hooke": True}


def coefficients(
    case: Case, scene: Scene, ti: int, tj: int, wall: bool = False
) -> GranularCoefficients:
    """The coefficients for contacts of particle type ``ti`` with type ``tj`` (0-based;
    with ``wall``, ``tj`` is the wall's type), from the case and its scene (tables and
    particles, ``build_scene(case)``), for a case :func:`lammps_unsupported` accepts
    (the caller checks it once, not a type pair at a time)."""
    contact = case.contact
    tangential = _TANGENTIAL[contact.tangential_model.mechanics][contact.normal]
    return _NORMAL[contact.normal](scene, ti, tj, wall, tangential)


def lammps_unsupported(case: Case, scene: Scene | None = None) -> str | None:
    """Why LAMMPS cannot run ``case`` as the reference's lammps dialect computes it (the
    field and the reason), or None. Wear is no reason (LAMMPS has none: its contacts are
    post-processed) unless it changes the mechanics. A wall's coefficients are one fix's:
    particles of several types on a wall need a fix each (one group a type). ``scene``:
    the case's, if built already (``build_scene(case)``)."""
    contact = case.contact
    if contact.normal not in _NORMAL:
        return (
            f"contact.normal: LAMMPS' pair_style granular has no counterpart of '{contact.normal}'"
        )
    if contact.tangential_model.mechanics not in _TANGENTIAL:
        return (
            f"contact.tangential: LAMMPS' pair_style granular has no counterpart of "
            f"'{contact.tangential}'"
        )
    for field, alias, why in _SETTINGS:
        if contact.settings.on(field):
            return f"contact.settings.{alias}: {why}, and LAMMPS cannot follow it"
    if _PER_CONTACT[contact.normal]:
        p = (scene if scene is not None else build_scene(case)).particles
        for t in np.unique(p.type):
            of = p.type == t
            if len(np.unique(p.radius[of])) > 1 or len(np.unique(p.mass[of])) > 1:
                return (
                    f"contact.normal: {contact.normal}'s stiffness and damping depend on each "
                    f"contact's R* and m* (characteristicVelocity), LAMMPS' takes one per "
                    f"type pair, and the particles of type {int(t) + 1} differ in radius "
                    f"or mass"
                )
    return None
