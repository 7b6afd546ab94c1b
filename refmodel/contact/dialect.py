"""Dialects of the contact model: how a production code computes the laws the kit models.

The same Hertz (or Hooke) normal force with a history tangential force is computed
differently by LIGGGHTS 3.8 and by LAMMPS' ``pair_style granular`` (29 Sep 2021). A
:class:`Dialect` names one variant of each switch where they differ (docs/model.md,
"Dialects", has the source lines):

- ``slip_arm``: the lever arm of the contact-point velocity, R - deltan/2
  (``contact_point``, LIGGGHTS) or R (``radius``, LAMMPS);
- ``wall_torque_arm``: a wall contact's torque arm, R - deltan/2 or R (a pair's is
  R - deltan/2 in both);
- ``history_update``: ``increment_project`` (shear += vtr dt, then projected onto the
  tangent plane) or ``rotate_increment`` (projected and rescaled to keep its length, then
  shear += vtr dt);
- ``coulomb_cap``: ``elastic`` (mu |Fn| caps kt |shear|, damping added while sticking) or
  ``total`` (it caps |-kt shear - gammat vtr|, the shear reset to match);
- ``damping``: ``liggghts`` (gamma from beta) or ``lammps`` (tsuji's alpha = p(C), LAMMPS'
  order of operations: refmodel.contact.lammps_damping);
- ``pair_history``: a pair's shear cleared at the next neighbour rebuild (``rebuild``) or
  as soon as it does not touch (``apart``).

The variants are looked up by value in refmodel.contact.registry (``SWITCHES``);
:func:`mechanics` resolves a dialect once into the models and kinematics the stepper runs.
``contact.dialect`` names a dialect of :data:`DIALECTS`: ``liggghts`` (the default) and
``lammps``; :meth:`Dialect.but` builds one with some switches changed, and
:func:`register_dialect` makes it a name a case may use.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

from refmodel.contact import registry
from refmodel.contact.base import NormalModel, TangentialModel
from refmodel.contact.kinematics import Geometry


@dataclass(frozen=True)
class Dialect:
    """One value of each switch (registry.SWITCHES); the defaults are LIGGGHTS'."""

    slip_arm: str = "contact_point"
    wall_torque_arm: str = "contact_point"
    history_update: str = "increment_project"
    coulomb_cap: str = "elastic"
    damping: str = "liggghts"
    pair_history: str = "rebuild"

    def __post_init__(self) -> None:
        for switch in registry.SWITCHES:
            # UnknownModel naming the values there are
            registry.variant(switch, getattr(self, switch))

    def switches(self) -> dict[str, str]:
        """Switch -> value, in the order of the fields."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def but(self, **switches: str) -> Dialect:
        """This dialect with ``switches`` changed (``LIGGGHTS.but(coulomb_cap="total")``)."""
        unknown = set(switches) - set(self.switches())
        if unknown:
            raise registry.unknown_switch(sorted(unknown)[0])
        return replace(self, **switches)

    def differences(self, other: Dialect) -> dict[str, str]:
        """The switches where this dialect differs from ``other``, with this one's values."""
        theirs = other.switches()
        return {s: v for s, v in self.switches().items() if theirs[s] != v}

    @property
    def name(self) -> str:
        """Its name in :data:`DIALECTS`, else ``liggghts+switch=value,...``."""
        for name, known in DIALECTS.items():
            if known == self:
                return name
        changed = self.differences(LIGGGHTS)
        return "liggghts+" + ",".join(f"{s}={v}" for s, v in changed.items())


#: LIGGGHTS 3.8 (the kit's model since its start)
LIGGGHTS = Dialect()
#: LAMMPS 29 Sep 2021 (Debian 20220106), ``pair_style granular`` and ``fix wall/gran granular``
LAMMPS = Dialect(
    slip_arm="radius",
    wall_torque_arm="radius",
    history_update="rotate_increment",
    coulomb_cap="total",
    damping="lammps",
    pair_history="apart",
)
#: the names of the two, as a case names them (``contact.dialect``)
LIGGGHTS_NAME = "liggghts"
LAMMPS_NAME = "lammps"
#: the dialects a case may name (``contact.dialect``)
DIALECTS: dict[str, Dialect] = {LIGGGHTS_NAME: LIGGGHTS, LAMMPS_NAME: LAMMPS}


def dialect(name: str) -> Dialect:
    """The dialect called ``name``; UnknownModel listing the names there are."""
    try:
        return DIALECTS[name]
    except KeyError:
        raise registry.UnknownModel(
            f"no dialect '{name}'; the dialects are {', '.join(map(repr, DIALECTS))}"
        ) from None


def register_dialect(d: Dialect) -> str:
    """Make ``d`` a dialect a case may name; returns its name (:attr:`Dialect.name`)."""
    name = d.name
    DIALECTS.setdefault(name, d)
    return name


def unregister_dialect(name: str) -> None:
    """Remove a dialect :func:`register_dialect` added (the named ones stay)."""
    if DIALECTS.get(name) not in (None, LIGGGHTS, LAMMPS):
        del DIALECTS[name]


@dataclass(frozen=True)
class Mechanics:
    """A dialect resolved for one contact model: what the stepper runs."""

    normal: NormalModel
    tangential: TangentialModel
    geometry: Geometry
    #: clear a particle pair's tangential history as soon as it does not touch
    clear_pairs_apart: bool


def mechanics(d: Dialect, normal: str, tangential: str) -> Mechanics:
    """The models and kinematics of dialect ``d`` for ``contact.normal`` ``normal`` and
    ``contact.tangential`` ``tangential``; UnknownModel if a name has no such variant."""
    v = registry.variant
    return Mechanics(
        normal=registry.normal_model(normal, d.damping),
        tangential=registry.tangential_model(tangential).dialect_variant(
            v("history_update", d.history_update), v("coulomb_cap", d.coulomb_cap)
        ),
        geometry=Geometry(
            v("slip_arm", d.slip_arm),
            v("wall_torque_arm", d.wall_torque_arm),
        ),
        clear_pairs_apart=v("pair_history", d.pair_history),
    )
