"""A whole scene, :class:`Case`: its tables, and the checks across them that no single
table can make (types, ids, required properties, overlaps, expectations)."""

from __future__ import annotations

from functools import cached_property
from typing import Annotated

import numpy as np
from pydantic import (
    Field,
    ValidationError,
    field_validator,
    model_validator,
)
from scipy.spatial import cKDTree

from refmodel.case.bodies import Particle, ParticleBlock, Wall
from refmodel.case.errors import field_path, located
from refmodel.case.expectations import EXPECT_QUANTITIES, Expectation
from refmodel.case.fields import (
    MAX_INITIAL_OVERLAP,
    NAME_PATTERN,
    Effect,
    Positive,
    StrictModel,
    sphere_mass,
)
from refmodel.case.schema import meta
from refmodel.case.tables import (
    Contact,
    Globals,
    Interaction,
    Material,
    OnOffField,
    Simulation,
)
from refmodel.contact import kinematics

#: Quantities the LIGGGHTS cross-check compares (``attrition check``), the keys of ``[check]``.
CHECK_QUANTITIES: tuple[str, ...] = (
    "x",
    "v",
    "omega",
    "radius",
    "mass",
    "attrition",
    "attritionFlux",
    "attrition_erosive",
    "attrition_abrasive",
    "coating",
    "surfaceLiquidContent",
    "frictionalHeatingPower",
    "frictionalHeat",
    "species_mass",
)


def _pair_key(key: str) -> tuple[int, int]:
    parts = key.split("-")
    if len(parts) != 2 or not all(p.isdigit() and p == str(int(p)) and int(p) >= 1 for p in parts):
        raise ValueError(f"the key '{key}' must look like 'I-J' with types I, J >= 1")
    i, j = int(parts[0]), int(parts[1])
    return (i, j) if i <= j else (j, i)


class Case(StrictModel):
    """A whole scene: one case file."""

    name: Annotated[str, Field(pattern=NAME_PATTERN, max_length=80)] = Field(
        description="Name of the case; in a case file, equal to the file's stem.",
        json_schema_extra=meta(unit=None),
    )
    description: str = Field(
        "", description="One line shown in listings.", json_schema_extra=meta(unit=None)
    )
    simulation: Simulation = Field(
        description="Time integration and sampling.", json_schema_extra=meta(unit=None)
    )
    contact: Contact = Field(
        Contact(),
        description="The contact model and its keywords.",
        json_schema_extra=meta(
            unit=None, if_absent="hertz and history/attrition, every keyword at its default"
        ),
    )
    materials: dict[str, Material] = Field(
        description="One table per atom type; the keys are the types 1, 2, ... N without "
        "gaps, as in LIGGGHTS.",
        json_schema_extra=meta(unit=None, key="T"),
    )
    interactions: dict[str, Interaction] = Field(
        description='One table per pair of types "I-J": every pair of 1..N exactly once, '
        '"J-I" being the same pair as "I-J".',
        json_schema_extra=meta(unit=None, key='"I-J"'),
    )
    globals: Globals = Field(
        default_factory=Globals,
        description="Global scalars of the model.",
        json_schema_extra=meta(unit=None, if_absent="empty"),
    )
    particles: list[Particle] = Field(
        default_factory=list,
        description="Spheres given one by one; with particle_blocks, at least one sphere in all.",
        json_schema_extra=meta(unit=None, if_absent="none"),
    )
    particle_blocks: list[ParticleBlock] = Field(
        default_factory=list,
        description="Generated spheres, after the listed ones.",
        json_schema_extra=meta(unit=None, if_absent="none"),
    )
    walls: list[Wall] = Field(
        default_factory=list,
        description="Infinite plane walls.",
        json_schema_extra=meta(unit=None, if_absent="none"),
    )
    check: dict[str, Positive] = Field(
        default_factory=dict,
        description="Tolerances of the LIGGGHTS cross-check, one per quantity "
        "(docs/harness.md); the reference model ignores them.",
        json_schema_extra=meta(unit="1", if_absent="the harness's defaults"),
    )
    expect: list[Expectation] = Field(
        default_factory=list,
        description="Expected values of the case's run, each with its tolerance and source "
        "(refmodel/study/expect.py, `attrition expect`).",
        json_schema_extra=meta(unit=None, if_absent="none"),
    )

    @field_validator("check")
    @classmethod
    def _known_quantities(cls, value: dict[str, float]) -> dict[str, float]:
        unknown = sorted(set(value) - set(CHECK_QUANTITIES))
        if unknown:
            raise ValueError(
                f"unknown quantity {', '.join(repr(k) for k in unknown)}; "
                f"known: {', '.join(CHECK_QUANTITIES)}"
            )
        return value

    @cached_property
    def bodies(self) -> tuple[Particle, ...]:
        """Every particle: the listed ones, then each block's, in order. LIGGGHTS atom
        IDs follow this order unless the listed particles give ids."""
        generated = [p for block in self.particle_blocks for p in block.particles()]
        return (*self.particles, *generated)

    def _origin(self, n: int) -> tuple[tuple[str, int], int]:
        """Where body ``n`` comes from: (("particles", n), n), or (("particle_blocks", b),
        k) for the k-th sphere of block b."""
        if n < len(self.particles):
            return ("particles", n), n
        n -= len(self.particles)
        for b, block in enumerate(self.particle_blocks):
            count = len(block.particles())
            if n < count:
                return ("particle_blocks", b), n
            n -= count
        raise IndexError(n)

    def origin(self, n: int) -> tuple[str, int]:
        """Where body ``n`` comes from as a pydantic location: ``("particles", n)``, or
        ``("particle_blocks", b)`` for a sphere of block b."""
        return self._origin(n)[0]

    def label(self, n: int) -> str:
        """Where body ``n`` comes from, as a field path."""
        where, k = self._origin(n)
        path = field_path(where)
        return f"{path} (its particle {k})" if where[0] == "particle_blocks" else path

    @field_validator("materials")
    @classmethod
    def _types_contiguous(cls, value: dict[str, Material]) -> dict[str, Material]:
        keys = sorted(value)
        for k in keys:
            if not (k.isdigit() and k == str(int(k))):
                raise ValueError(
                    f"key '{k}' is not one of the atom types 1, 2, ... written plainly"
                )
        if sorted(int(k) for k in keys) != list(range(1, len(keys) + 1)):
            raise ValueError("material types must be 1..N without gaps, as in LIGGGHTS")
        return value

    @property
    def skin(self) -> float:
        """Neighbour-list skin (m): ``simulation.skin``, else half the smallest diameter."""
        given = self.simulation.skin
        return given if given is not None else 0.5 * min(p.diameter for p in self.bodies)

    @property
    def n_types(self) -> int:
        return len(self.materials)

    def material(self, t: int) -> Material:
        return self.materials[str(t)]

    def interaction(self, ti: int, tj: int) -> Interaction:
        """The properties of type pair (ti, tj), in either order."""
        return self._pairs[(min(ti, tj), max(ti, tj))]

    @cached_property
    def _pairs(self) -> dict[tuple[int, int], Interaction]:
        # once a case: an ensemble's case has hundreds of type pairs, each looked up often
        return {_pair_key(k): v for k, v in self.interactions.items()}

    @model_validator(mode="after")
    def _cross_checks(self) -> Case:
        self._check_blocks()
        self._check_interactions()
        self._check_types_and_ids()
        self._check_required_properties()
        self._check_bounded_shrinking()
        self._check_overlaps()
        self._check_expectations()
        return self

    @property
    def body_ids(self) -> tuple[int, ...]:
        """Atom id of every body, in ``bodies`` order: the given ids, else 1, 2, ..."""
        return tuple(p.id if p.id is not None else k + 1 for k, p in enumerate(self.bodies))

    def _check_expectations(self) -> None:
        """What an ``[[expect]]`` entry names must exist in this scene."""
        ids = set(self.body_ids)
        s = self.contact.settings
        needs = {
            "coating": (s.on("coating_attrition"), "coatingAttrition on"),
            "species_mass": (s.coating_species_name is not None, "coatingSpeciesName"),
            "frictionalHeat": (s.on("heating_tangential_history"), "heating_tangential_history on"),
            # m dv/dt is the force only while the mass stays
            "peak_force": (not s.on("change_particle_mass"), "changeParticleMass off"),
        }
        n_bodies = len(self.bodies)
        seen: dict[tuple[str, int | None, str], int] = {}
        for n, e in enumerate(self.expect):
            if e.particle is not None and e.particle not in ids:
                raise located(("expect", n, "particle"), f"no particle has id {e.particle}")
            ok, setting = needs.get(e.quantity, (True, ""))
            if not ok:
                raise located(("expect", n, "quantity"), f"{e.quantity} needs {setting}")
            of = EXPECT_QUANTITIES[e.quantity].of
            if of == "contact" and n_bodies > 2:
                raise located(
                    ("expect", n, "quantity"),
                    f"{e.quantity} is measured on a scene of one or two particles, not {n_bodies}",
                )
            if e.uses_converged and n_bodies > 2:
                raise located(
                    ("expect", n, "source"),
                    f"the converged mode solves one or two particles, not {n_bodies}",
                )
            key = (e.quantity, e.particle, e.source)
            if key in seen:
                raise located(
                    ("expect", n),
                    f"repeats expect[{seen[key]}] (same quantity, particle and source)",
                )
            seen[key] = n

    def _check_blocks(self) -> None:
        for b, block in enumerate(self.particle_blocks):
            try:
                if not block.particles():
                    raise ValueError("the box holds no particle")
            except ValueError as err:
                raise located(("particle_blocks", b), str(err)) from None
        if not self.bodies:
            raise located(("particles",), "a case needs at least one particle or particle block")
        if self.particle_blocks and any(p.id is not None for p in self.particles):
            raise located(("particles",), "ids cannot be given together with particle_blocks")

    def _check_interactions(self) -> None:
        seen: dict[tuple[int, int], str] = {}
        for key in self.interactions:
            try:
                pair = _pair_key(key)
            except ValueError as err:
                raise located(("interactions", key), str(err)) from None
            if pair in seen:
                raise located(("interactions", key), f"names the same type pair as '{seen[pair]}'")
            if max(pair) > self.n_types:
                raise located(("interactions", key), f"type {max(pair)} has no [materials] entry")
            seen[pair] = key
        for i in range(1, self.n_types + 1):
            for j in range(i, self.n_types + 1):
                if (i, j) not in seen:
                    raise located(
                        ("interactions", f"{i}-{j}"),
                        "the table of this type pair is missing (every pair of material "
                        "types needs one)",
                    )

    def _check_types_and_ids(self) -> None:
        for n, p in enumerate(self.bodies):
            if p.type > self.n_types:
                raise self._body_error(n, ("type",), f"type {p.type} has no [materials] entry")
        for n, w in enumerate(self.walls):
            if w.type > self.n_types:
                raise located(("walls", n, "type"), f"type {w.type} has no [materials] entry")
        ids = [p.id for p in self.particles]
        given = [i for i in ids if i is not None]
        if given and len(given) != len(ids):
            k = ids.index(None)
            raise located(("particles", k, "id"), "give an id to every particle or to none")
        first: dict[int, int] = {}
        for k, i in enumerate(ids):
            if i is None:
                continue
            if i in first:
                raise located(
                    ("particles", k, "id"),
                    f"ids must be unique: {i} is also the id of particles[{first[i]}]",
                )
            first[i] = k

    def _check_required_properties(self) -> None:
        s = self.contact.settings
        normal, tangential = self.contact.normal_model, self.contact.tangential_model
        particle_types = sorted({p.type for p in self.bodies})
        for field in normal.global_coefficients:
            if getattr(self.globals, field) is None:
                alias = str(Globals.model_fields[field].alias)
                raise located(("globals", alias), f"required by normal model {normal.name}")
        for key, inter in self.interactions.items():
            for field in tangential.pair_properties:
                if getattr(inter, field) is None:
                    alias = str(Interaction.model_fields[field].alias)
                    raise located(
                        ("interactions", key, alias), f"required by tangential {tangential.name}"
                    )
        if not tangential.wears:
            return
        for key, inter in self.interactions.items():
            if s.on("use_velocity_limit") and inter.velocity_limit is None:
                raise located(
                    ("interactions", key, "velocityLimit"), "required by useVelocityLimit on"
                )
            if s.on("use_force_limit") and inter.force_limit is None:
                raise located(("interactions", key, "forceLimit"), "required by useForceLimit on")
        for t in particle_types:
            mat = self.material(t)
            if s.on("use_attrition_limit") and mat.attrition_limit is None:
                raise located(
                    ("materials", str(t), "attritionLimit"),
                    "required by useAttritionLimit on (a particle has this type)",
                )
            if s.on("coating_attrition") and mat.max_moisture is None:
                raise located(
                    ("materials", str(t), "maxMoisture"),
                    "required by coatingAttrition on (a particle has this type)",
                )
        if s.on("coating_attrition") and self.globals.coating_init is None:
            if any(p.coating is None for p in self.bodies):
                raise located(
                    ("globals", "coatingInit"),
                    "required by coatingAttrition on (unless every particle sets coating)",
                )
        name = s.coating_species_name
        if name is not None:
            for n, p in enumerate(self.bodies):
                where = ("species_mass", name)
                if name not in p.species_mass:
                    raise self._body_error(n, where, "required by coatingSpeciesName")
                mass = sphere_mass(p.diameter, p.density)
                if p.species_mass[name] > mass:
                    raise self._body_error(n, where, f"exceeds the particle's mass ({mass:.6g} kg)")

    def effect_allowed(self, effect: Effect) -> bool:
        """Whether ``simulation.effects`` (if given) lets ``effect`` run."""
        effects = self.simulation.effects
        return effects is None or effect in effects

    def initial_coating(self, n: int) -> float:
        """Body n's coating at the start, a fraction of its volume: its own ``coating``,
        else ``globals.coatingInit``, else 0."""
        p = self.bodies[n]
        return p.coating if p.coating is not None else (self.globals.coating_init or 0.0)

    def attrition_bounds(self, n: int, mass: float | None = None) -> list[float]:
        """The bounds the settings and effects put on body n's attrition (empty: it has
        none): attritionLimit (times the starting coating with coatingAttrition), the
        starting coating, and the coatingSpeciesName species over the body's mass
        (``mass`` kg, default sphere_mass's; the closed forms give their own)."""
        p, s = self.bodies[n], self.contact.settings
        coating0 = self.initial_coating(n)
        coating = s.on("coating_attrition") and self.effect_allowed("coating")
        bounds = []
        if s.on("use_attrition_limit") and self.effect_allowed("attrition_limit"):
            limit = self.material(p.type).attrition_limit or 0.0  # required where it wears
            bounds.append(limit * coating0 if coating else limit)
        if coating:
            bounds.append(coating0)
        name = s.coating_species_name
        if name is not None and self.effect_allowed("species"):
            m = sphere_mass(p.diameter, p.density) if mass is None else mass
            bounds.append(p.species_mass[name] / m)
        return bounds

    def _check_bounded_shrinking(self) -> None:
        """With changeParticleMass or changeParticleSize on, every particle's attrition
        must stay below 1: a particle that wore away whole would get zero mass or size."""
        s = self.contact.settings
        changes: tuple[tuple[str, OnOffField, Effect], ...] = (
            ("changeParticleMass", "change_particle_mass", "mass_change"),
            ("changeParticleSize", "change_particle_size", "size_change"),
        )
        shrinking = [
            k for k, field, effect in changes if s.on(field) and self.effect_allowed(effect)
        ]
        if not shrinking or not self.contact.tangential_model.wears:
            return
        for n in range(len(self.bodies)):
            bounds = self.attrition_bounds(n)
            if not bounds or min(bounds) >= 1.0:
                raise self._body_error(
                    n,
                    (),
                    f"{' and '.join(shrinking)} on needs the particle's "
                    "attrition bounded below 1 (useAttritionLimit with attritionLimit < 1, a "
                    "coating below 1, or a species mass below the particle's mass): a particle "
                    "that wore away whole would have no mass or size left",
                )

    def _check_overlaps(self) -> None:
        ps = self.bodies
        x = np.array([p.position for p in ps])
        r = np.array([p.radius for p in ps])
        if len(ps) > 1:
            pairs = cKDTree(x).query_pairs(2.0 * float(r.max()), output_type="ndarray")
            a, b = pairs[:, 0], pairs[:, 1]
            overlap = kinematics.pair_overlap(np.linalg.norm(x[a] - x[b], axis=1), r[a] + r[b])
            bad = np.flatnonzero(overlap > MAX_INITIAL_OVERLAP * np.minimum(r[a], r[b]))
            if len(bad):
                k = bad[np.argmin(np.minimum(a[bad], b[bad]))]
                first, second = sorted((int(a[k]), int(b[k])))
                # located at the later body: the one placed on top of the other
                raise self._body_error(
                    second,
                    ("position",),
                    f"overlaps {self.label(first)} by {overlap[k]:.6g} m, more than "
                    f"{MAX_INITIAL_OVERLAP:g} of the smaller radius",
                )
        for n, w in enumerate(self.walls):
            overlap = -kinematics.wall_gap(x[:, w.axis], w.offset, r)
            bad = np.flatnonzero(overlap > MAX_INITIAL_OVERLAP * r)
            if len(bad):
                k = int(bad[0])
                raise self._body_error(
                    k,
                    ("position",),
                    f"overlaps walls[{n}] by {overlap[k]:.6g} m, more than "
                    f"{MAX_INITIAL_OVERLAP:g} of its radius",
                )

    def _body_error(self, n: int, loc: tuple[str | int, ...], msg: str) -> ValidationError:
        """An error about body ``n`` at ``loc`` within it; a generated sphere is located
        at its block, and the message names which of the block's spheres it is."""
        where, k = self._origin(n)
        if where[0] == "particle_blocks":
            block = self.particle_blocks[where[1]]
            if loc and getattr(block, str(loc[0]), None) is None:
                loc = ()  # not a field the block sets (position; type given as types)
            msg = f"its particle {k}: {msg}"
        return located((*where, *loc), msg)
