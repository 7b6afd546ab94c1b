"""LIGGGHTS 3.8's own bounds on a scene: properties of the LIGGGHTS engines, not of the
model (the reference computes any scene its equations can; refmodel/case/).

LIGGGHTS checks these while it reads the properties (``global_properties.cpp``,
``sanity_checks``; units si) and stops with an ERROR; a case outside them is "not
runnable" in a LIGGGHTS engine (harness/engines/registry.py), which ``attrition check`` reports
with the reason instead of running it.
"""

from __future__ import annotations

from dataclasses import dataclass

from refmodel.case.model import Case

#: the tangential model the add-on (harness/engines/liggghts/addon/) adds to LIGGGHTS 3.8,
#: registered at run time
ADDON_TANGENTIAL = ("history/attrition",)


@dataclass(frozen=True)
class LiggghtsLimits:
    """The bounds of one LIGGGHTS build (SI units): Pa, m/s."""

    #: ``youngsModulus >= 5e6 required for SI units``
    min_youngs_modulus: float = 5.0e6
    #: ``0 <= poissonsRatio <= 0.5 required``
    poissons_ratio: tuple[float, float] = (0.0, 0.5)
    #: ``0.05 < coefficientRestitution <= 1 required`` (lower bound excluded)
    restitution: tuple[float, float] = (0.05, 1.0)
    #: ``characteristicVelocity >= 1e-2 required for SI units`` (read by hooke only)
    min_characteristic_velocity: float = 1.0e-2
    #: above this youngsModulus LIGGGHTS 3.8 runs only with ``hard_particles yes``, which
    #: lifts that one check and changes nothing else: the script writer says it then
    hard_particles_above: float = 1.0e9
    #: the largest atom id (``tagint`` is a 32-bit int: lmptype.h, LAMMPS_SMALLBIG);
    #: 2147483647 runs, measured with ``atom_modify map hash``
    max_atom_id: int = 2**31 - 1
    #: the contact models of the build, by their keywords (the case's names for them);
    #: the add-on adds ADDON_TANGENTIAL
    normal_models: tuple[str, ...] = ("hertz", "hooke")
    tangential_models: tuple[str, ...] = ("no_history", "history")

    def has_normal(self, model: str) -> bool:
        """Whether the build has normal model ``model``."""
        return model in self.normal_models

    def has_tangential(self, model: str, addon: bool) -> bool:
        """Whether the build (with the add-on's models if ``addon``) has tangential
        model ``model``."""
        return model in self.tangential_models or (addon and model in ADDON_TANGENTIAL)

    def not_runnable(self, case: Case) -> str | None:
        """Why LIGGGHTS refuses ``case`` (the first bound it breaks, naming the field),
        else None. Every type and type pair counts: the script writes them all."""
        if not self.has_normal(case.contact.normal):
            return f"contact.normal: LIGGGHTS has no normal model '{case.contact.normal}'"
        too_large = id_above(case, self.max_atom_id, "LIGGGHTS")
        if too_large is not None:
            return too_large
        for t, m in sorted(case.materials.items(), key=lambda kv: int(kv[0])):
            if m.youngs_modulus < self.min_youngs_modulus:
                return (
                    f"materials.{t}.youngsModulus = {m.youngs_modulus:g} Pa is below "
                    f"LIGGGHTS' minimum {self.min_youngs_modulus:g} Pa"
                )
            lo, hi = self.poissons_ratio
            if not lo <= m.poissons_ratio <= hi:
                return (
                    f"materials.{t}.poissonsRatio = {m.poissons_ratio:g} is outside "
                    f"LIGGGHTS' range {lo:g} <= poissonsRatio <= {hi:g}"
                )
        for key, inter in case.interactions.items():
            lo, hi = self.restitution
            e = inter.coefficient_restitution
            if not lo < e <= hi:
                return (
                    f'interactions."{key}".coefficientRestitution = {e:g} is outside '
                    f"LIGGGHTS' range {lo:g} < e <= {hi:g}"
                )
        vc = case.globals.characteristic_velocity
        # LIGGGHTS reads characteristicVelocity only for a normal model that takes it
        takes_vc = "characteristic_velocity" in case.contact.normal_model.global_coefficients
        if takes_vc and vc is not None:
            if vc < self.min_characteristic_velocity:
                return (
                    f"globals.characteristicVelocity = {vc:g} m/s is below LIGGGHTS' "
                    f"minimum {self.min_characteristic_velocity:g} m/s"
                )
        return None

    def hard_particles(self, case: Case) -> bool:
        """Whether the script must say ``hard_particles yes`` (a material above the bound)."""
        return any(m.youngs_modulus > self.hard_particles_above for m in case.materials.values())


def id_above(case: Case, largest: int, program: str) -> str | None:
    """The first particle whose ``id`` is above ``largest``, the largest atom id
    ``program`` takes (naming the field), else None: the engines' data files number the
    atoms with the case's ids (harness.engines.liggghts.script.write_data)."""
    for k, p in enumerate(case.particles):
        if p.id is not None and p.id > largest:
            return f"particles[{k}].id = {p.id} is above {program}' largest atom id {largest}"
    return None


#: Debian's LIGGGHTS-PUBLIC 3.8.0, which both LIGGGHTS engines run on
LIGGGHTS_3_8 = LiggghtsLimits()
