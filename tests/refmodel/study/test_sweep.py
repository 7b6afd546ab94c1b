"""Sweeps (refmodel/study/sweep/, ``attrition sweep``): the impact
helpers against their definitions, member order, seeded values, errors, laziness,
shards and their merge, and the erosion column against Ghadiri and Zhang's closed form.

The runs use bundled cases with a coarser step (4e-6 s instead of 5e-7 s: some 300 steps
a member) so that a member runs in a tenth of a second; erosion happens once, at the
first step in contact, with the normal speed that free flight keeps exactly, so the
coarse step does not change it."""

from __future__ import annotations

import csv
import math
import tracemalloc
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conftest import CASES, approx, variant
from typer.testing import CliRunner

import refmodel.study.sweep.chunks as chunks_module
import refmodel.study.sweep.spec as spec_module
from attrition.cli import app
from refmodel.case.model import Case
from refmodel.study.sweep.chunks import CHUNK_MEMBERS, shard_range
from refmodel.study.sweep.errors import SweepError
from refmodel.study.sweep.files import load_sweep_file, parse_vary
from refmodel.study.sweep.folder import SweepOutputError
from refmodel.study.sweep.merge import merge
from refmodel.study.sweep.run import run_sweep
from refmodel.study.sweep.spec import AxisSpec, Sweep, make_sweep
from refmodel.study.sweep.values import Values

runner = CliRunner()

#: the coarse step of the runs here and a duration that holds the first contact
SHORT = {"simulation.timestep": 4e-6, "simulation.duration": 1.2e-3}


def short(name: str, **changes: Any) -> Case:
    """A bundled case with the coarse step."""
    return variant(name, **SHORT, **changes)


def short_file(tmp_path: Path, name: str) -> Path:
    """The bundled case ``name`` with the coarse step, written as ``<tmp>/<name>.toml``."""
    text = (CASES / f"{name}.toml").read_text()
    text = text.replace("timestep = 5.0e-7", "timestep = 4.0e-6")
    text = text.replace("duration = 1.5e-3", "duration = 1.2e-3")
    text = text.split("\n[[expect]]")[0]  # the expected values hold for the file as it was
    path = tmp_path / f"{name}.toml"
    path.write_text(text)
    return path


def sweep_of(case: Case, *vary: str, **kwargs: Any) -> Sweep:
    return make_sweep(case, [parse_vary(v) for v in vary], **kwargs)


def read_csv(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


# -- the impact helpers ----------------------------------------------------------------


def measured(case: Case) -> tuple[float, float, np.ndarray, np.ndarray]:
    """Speed, angle (degrees), relative velocity and normal of a member, from its
    particles and walls alone: n from the wall (z = 0 below the sphere) or from
    particle 2's centre to particle 1's."""
    p = case.particles[0]
    if len(case.particles) == 2:
        q = case.particles[1]
        d = np.subtract(p.position, q.position)
        n, w = d / np.linalg.norm(d), np.subtract(p.velocity, q.velocity)
    else:
        assert case.walls[0].plane == "zplane" and p.position[2] > case.walls[0].offset
        n, w = np.array([0.0, 0.0, 1.0]), np.subtract(p.velocity, case.walls[0].velocity)
    speed = float(np.linalg.norm(w))
    return speed, math.degrees(math.acos(float(-w @ n) / speed)), w, n


@pytest.mark.parametrize(
    ("name", "tangent"),
    [
        ("oblique_pw_45", (1.0, 0.0, 0.0)),  # the base velocity's tangential part: +x
        ("oblique_pp_30", (0.0, 1.0, 0.0)),  # v1 - v2 = (1.73, 1, 0), n = -x: +y
        ("normal_pw", (1.0, 0.0, 0.0)),  # head-on: the axis least aligned with n = +z
    ],
)
def test_impact_helpers_give_the_asked_speed_angle_and_spin(
    name: str, tangent: tuple[float, float, float]
) -> None:
    base = variant(name)
    sweep = sweep_of(base, "impact.angle=0,20,45,80", "impact.speed=0.5,3", "impact.spin=-100,50")
    t = np.array(tangent)
    for member in sweep.members():
        case = sweep.build(member)
        angle, speed, spin = member.values
        got_speed, got_angle, w, n = measured(case)
        assert got_speed == approx(speed, rel=1e-14)
        assert got_angle == approx(angle, abs=1e-9)
        # w lies in the plane of n and t, on t's side
        assert float(w @ np.cross(n, t)) == approx(0.0, abs=1e-14 * speed)
        assert float(w @ t) >= 0.0
        omega = np.array(case.particles[0].omega)
        assert float(omega @ np.cross(n, t)) == approx(spin, rel=1e-14)
        assert omega == approx(spin * np.cross(n, t), rel=1e-14, abs=1e-14)
        if len(base.particles) == 2:  # only particle 1 changes
            assert case.particles[1] == base.particles[1]


def test_a_positive_spin_is_the_rolling_sense() -> None:
    # a sphere above the wall z = 0 moving along +x rolls with omega_y = v_x / r > 0
    sweep = sweep_of(variant("oblique_pw_45"), "impact.spin=10")
    (_, case), *_ = sweep.cases()
    assert case.particles[0].omega == approx((0.0, 10.0, 0.0), abs=0.0)


def test_speed_and_angle_commute() -> None:
    base = variant("oblique_pp_30")
    a = sweep_of(base, "impact.angle=10,60", "impact.speed=0.7,2.5")
    b = sweep_of(base, "impact.speed=0.7,2.5", "impact.angle=10,60")
    built_b = {m.values: sweep_case for m, sweep_case in b.cases()}
    for member, case in a.cases():
        other = built_b[(member.values[1], member.values[0])]
        assert case.particles[0].velocity == other.particles[0].velocity
    # speed alone keeps the base direction; angle alone keeps the base speed (2 m/s)
    (_, only_speed), *_ = sweep_of(base, "impact.speed=4").cases()
    assert only_speed.particles[0].velocity == approx((2 * 1.7320508075688772, 2.0, 0.0), rel=1e-15)
    (_, only_angle), *_ = sweep_of(base, "impact.angle=0").cases()
    assert only_angle.particles[0].velocity == approx((2.0, 0.0, 0.0), rel=1e-15)


# -- values, order, seeds --------------------------------------------------------------


def test_product_has_the_first_axis_slowest_and_zip_pairs_values() -> None:
    base = variant("normal_pw")
    product = sweep_of(base, "impact.speed=1,2,3", "materials.1.youngsModulus=5e6,6e6")
    assert product.total == 6
    assert [m.values for m in product.members()] == [
        (s, e) for s in (1.0, 2.0, 3.0) for e in (5e6, 6e6)
    ]
    assert [m.index for m in product.members()] == list(range(6))
    zipped = sweep_of(base, "impact.speed=1,2,3", "impact.angle=0,10,20", combine="zip")
    assert zipped.total == 3
    assert [m.values for m in zipped.members()] == [(1.0, 0.0), (2.0, 10.0), (3.0, 20.0)]
    with pytest.raises(SweepError, match=r"impact.speed 3, impact.angle 2"):
        sweep_of(base, "impact.speed=1,2,3", "impact.angle=0,10", combine="zip")


def test_generators_give_their_values() -> None:
    assert Values("linspace", (0.0, 85.0, 18)).generate(None)[[0, 1, -1]] == approx(
        [0.0, 5.0, 85.0], rel=1e-15
    )
    assert Values("logspace", (1e6, 1e9, 4)).generate(None) == approx(
        [1e6, 1e7, 1e8, 1e9], rel=1e-14
    )
    assert parse_vary("impact.speed=2").values == Values("values", (2.0,))


def test_random_values_are_reproducible_with_a_seed_and_differ_with_another() -> None:
    base = variant("normal_pw")

    def drawn(seed: int | None) -> tuple[np.ndarray, np.ndarray, int | None]:
        s = sweep_of(
            base,
            "impact.angle=uniform:0:80:500",
            "materials.1.youngsModulus=loguniform:1e6:1e9:500",
            combine="zip",
            seed=seed,
        )
        return s.axes[0].values, s.axes[1].values, s.seed

    a1, e1, _ = drawn(7)
    a2, e2, _ = drawn(7)
    a3, e3, _ = drawn(8)
    assert (a1 == a2).all() and (e1 == e2).all()
    assert not (a1 == a3).any() and not (e1 == e3).any()
    assert a1.min() >= 0.0 and a1.max() <= 80.0
    assert e1.min() >= 1e6 and e1.max() <= 1e9
    # log-uniform: log10 E is uniform on [6, 9], its mean 7.5 within 4 standard errors
    assert float(np.log10(e1).mean()) == approx(7.5, abs=4 * 3 / math.sqrt(12 * 500))
    _, _, seed = drawn(None)
    again = sweep_of(base, "impact.angle=uniform:0:80:500", seed=seed)
    assert seed is not None and (again.axes[0].values == drawn(seed)[0]).all()


# -- errors ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("vary", "message"),
    [
        (
            "materials.3.youngsModulus=1e7",
            "--vary materials.3.youngsModulus: materials has no key '3'",
        ),
        ("materials.1.youngModulus=1e7", "'youngModulus' is not a field of materials.1"),
        ("particles.2.diameter=0.01", "'2' is not one of 1..1"),
        ("particles.1.velocity.3=1", "particles.1.velocity has components 0..2"),
        ("particles.1.velocity=1", "particles.1.velocity is not a number of the case"),
        (
            "contact.settings.useVelocityLimit=1",
            "contact.settings.useVelocityLimit is not a number",
        ),
        ("impact.angle=95", "--vary impact.angle: 95.0 deg is outside 0..90"),
        ("impact.speed=-1", "--vary impact.speed: -1.0 m/s is outside >= 0"),
        ("impact.sped=1", "--vary impact.sped: not an impact helper"),
        ("impact.angle=logspace:0:10:3", "logspace needs start and stop > 0"),
        ("impact.angle=linspace:0:10", "linspace takes start, stop and count"),
        ("impact.angle=linspace:0:10:2.5", "the count must be a whole number"),
        ("impact.angle=0,x", "'0,x' is not a list of numbers"),
        ("simulation.output_every=1.5,2", "the field takes whole numbers, not 1.5"),
    ],
)
def test_a_bad_axis_is_an_error_naming_it(vary: str, message: str) -> None:
    with pytest.raises(SweepError) as err:
        sweep_of(variant("normal_pw"), vary)
    assert message in str(err.value)


def test_an_invalid_member_names_its_values_the_field_and_the_reason() -> None:
    sweep = sweep_of(variant("normal_pw"), "impact.speed=1,2", "materials.1.poissonsRatio=0.4,0.7")
    with pytest.raises(SweepError) as err:
        sweep.validate()
    assert str(err.value) == (
        "member 1 (impact.speed=1.0, materials.1.poissonsRatio=0.7): "
        "materials.1.poissonsRatio: Input should be less than or equal to 0.5"
    )


def test_impact_helpers_refuse_an_axis_that_moves_their_frame() -> None:
    with pytest.raises(SweepError, match="particles.1.position.2: cannot be varied together"):
        sweep_of(variant("normal_pw"), "impact.angle=0,10", "particles.1.position.2=0.006")


def test_a_sweep_file_error_names_the_file_and_the_table(tmp_path: Path) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(
        'case = "normal_pw"\n[[vary]]\npath = "impact.speed"\nvalues = [1]\nlinspace = [0, 1, 2]\n'
    )
    with pytest.raises(SweepError, match=r"bad.toml: vary\[0\]: give exactly one of"):
        load_sweep_file(path)
    path.write_text(
        'case = "normal_pw"\ncombine = "cross"\n[[vary]]\npath = "impact.speed"\nvalues = [1]\n'
    )
    with pytest.raises(SweepError, match=r"bad.toml: combine: must be 'product' or 'zip'"):
        load_sweep_file(path)


# -- laziness and chunks -------------------------------------------------------------------


def test_a_hundred_thousand_members_are_generated_lazily(monkeypatch: pytest.MonkeyPatch) -> None:
    built = []
    real = spec_module.parse_case
    monkeypatch.setattr(spec_module, "parse_case", lambda *a: built.append(1) or real(*a))
    sweep = sweep_of(
        variant("oblique_pw_45"),
        "materials.1.youngsModulus=logspace:1e6:1e9:100",
        "impact.angle=uniform:0:80:1000",
        seed=1,
    )
    assert sweep.total == 100_000
    tracemalloc.start()
    count = 0
    for member in sweep.members():
        assert member.index == count
        count += 1
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert count == 100_000 and built == []
    # a list of 100,000 members would take some 20 MB; the generator holds one at a time
    assert peak < 200_000, peak
    m = sweep.member(12_345)
    assert m.values == (sweep.axes[0].values[12], sweep.axes[1].values[345])
    sweep.build(m)
    assert built == [1]


def test_members_run_in_chunks_in_member_order(monkeypatch: pytest.MonkeyPatch) -> None:
    calls: list[list[float]] = []

    def fake_run(cases: list[Case], mode: str, progress: Any, numbers: Any) -> list[None]:
        calls.append([c.particles[0].velocity[2] for c in cases])
        return [None] * len(cases)

    monkeypatch.setattr(chunks_module, "run_members", fake_run)
    sweep = sweep_of(variant("normal_pw"), "impact.speed=linspace:1:10:10")
    chunks = list(chunks_module.run_chunks(sweep, 1, 10, chunk=4))
    assert [len(c) for c in calls] == [4, 4, 1]
    assert [-v for c in calls for v in c] == approx(list(range(2, 11)), rel=1e-15)
    assert [m.index for members, _ in chunks for m in members] == list(range(1, 10))
    assert CHUNK_MEMBERS >= 64


def test_a_failed_run_leaves_nothing_half_written(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    def failing(cases: list[Case], mode: str, progress: Any, numbers: Any) -> list[None]:
        raise RuntimeError("engine failure")

    monkeypatch.setattr(chunks_module, "run_members", failing)
    with pytest.raises(RuntimeError):
        run_sweep(sweep_of(variant("normal_pw"), "impact.speed=1,2"), tmp_path)
    assert list(tmp_path.iterdir()) == []


def test_shards_cover_every_member_once() -> None:
    for total in (0, 1, 5, 6, 100_001):
        for n in (1, 2, 3, 7):
            blocks = [shard_range(total, k, n) for k in range(1, n + 1)]
            assert blocks[0][0] == 0 and blocks[-1][1] == total
            assert all(a[1] == b[0] for a, b in zip(blocks, blocks[1:], strict=False))
            sizes = [b - a for a, b in blocks]
            assert max(sizes) - min(sizes) <= 1


# -- runs: the erosion column, shards, the command line ------------------------------------


def erosion(case: Case, speed: float) -> float:
    """Ghadiri and Zhang: xi_e = alpha_e u^2 rho d for the sphere on wall type 2."""
    p = case.particles[0]
    alpha = case.interaction(p.type, case.walls[0].type).erosive_wear_severity
    assert alpha is not None
    return alpha * speed**2 * p.density * p.diameter


def test_the_erosion_column_follows_the_closed_form(tmp_path: Path) -> None:
    # no gravity: the sphere reaches the wall at the speed it starts with, exactly, and
    # erodes once with it, so the closed form holds to round-off (the order of the
    # products), whatever the step
    case = short("normal_pw")
    run_sweep(sweep_of(case, "impact.speed=0.5,1,2,4"), tmp_path)
    rows = read_csv(tmp_path / "sweep.csv")
    assert [float(r["impact.speed"]) for r in rows] == [0.5, 1.0, 2.0, 4.0]
    for r in rows:
        expected = erosion(case, float(r["impact.speed"]))
        assert float(r["attrition_erosive_1"]) == approx(expected, rel=1e-12)
        assert r["no_contact"] == ""


def test_the_erosion_column_is_zero_up_to_the_velocity_limit(tmp_path: Path) -> None:
    case = short("velocity_limit_below")  # useVelocityLimit on, velocityLimit 1.5 m/s
    limit = case.interaction(1, 2).velocity_limit
    assert limit == 1.5
    run_sweep(sweep_of(case, "impact.speed=1,1.5,1.6,3"), tmp_path)
    for r in read_csv(tmp_path / "sweep.csv"):
        u = float(r["impact.speed"])
        expected = erosion(case, u) if u > limit else 0.0
        assert float(r["attrition_erosive_1"]) == approx(expected, rel=1e-12)


def test_the_command_line_writes_the_files_and_plots(tmp_path: Path) -> None:
    case = short_file(tmp_path, "oblique_pw_45")
    spec = tmp_path / "angles.toml"
    spec.write_text(
        f'case = "{case.name}"\n\n[[vary]]\npath = "impact.angle"\nlinspace = [0.0, 60.0, 3]\n'
    )
    out = tmp_path / "out"
    res = runner.invoke(app, ["sweep", str(spec), "--out", str(out), "--quiet"])
    assert res.exit_code == 0, res.output
    assert "3 members" in res.output
    rows = read_csv(out / "sweep.csv")
    assert [r["member"] for r in rows] == ["0", "1", "2"]
    assert [float(r["impact.angle"]) for r in rows] == [0.0, 30.0, 60.0]
    assert list(rows[0])[:3] == ["member", "impact.angle", "vx_1"]
    assert "coating_1" not in rows[0] and "frictionalHeat_1" not in rows[0]
    import json

    meta = json.loads((out / "sweep.json").read_text())
    assert meta["engine"] == "reference" and meta["mode"] == "standard"
    assert meta["members"] == {"total": 3, "start": 0, "stop": 3, "shard": None}
    assert meta["spec"]["vary"] == [{"path": "impact.angle", "linspace": [0.0, 60.0, 3]}]
    units = {c["name"]: c["unit"] for c in meta["columns"]}
    assert units["impact.angle"] == "deg" and units["contact_duration"] == "s"
    assert units["omegay_1"] == "rad/s" and units["attrition_1"] == "1"
    assert meta["plots"] == ["outcomes.png"]
    assert (out / "outcomes.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # the same with --vary on the case file, a second axis: heat maps
    out2 = tmp_path / "out2"
    res = runner.invoke(
        app,
        ["sweep", "run", str(case), "--vary", "impact.angle=0,60", "--vary",
         "impact.speed=1,2", "--out", str(out2), "--quiet"],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    for name in ("wear_map.png", "restitution_map.png"):
        assert (out2 / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_command_line_refuses_an_invalid_member_before_running(tmp_path: Path) -> None:
    out = tmp_path / "out"
    res = runner.invoke(
        app,
        ["sweep", "normal_pw", "--vary", "materials.1.poissonsRatio=0.3,0.6", "--out", str(out)],
    )
    assert res.exit_code == 2
    assert "member 1 (materials.1.poissonsRatio=0.6)" in res.output
    assert not out.exists()


@pytest.fixture(scope="module")
def shards(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """One sweep of 5 members (a random axis: seeded) run whole and in three shards,
    and a shard of another sweep."""
    root = tmp_path_factory.mktemp("shards")
    case = str(short_file(root, "normal_pw"))
    vary = ["--vary", "impact.speed=uniform:0.5:3:5", "--seed", "11", "--quiet"]
    out = {}
    for label, extra in [
        ("whole", []),
        *[(f"{k}", ["--shard", f"{k}/3"]) for k in (1, 2, 3)],
    ]:
        out[label] = root / label
        res = runner.invoke(app, ["sweep", case, *vary, *extra, "--out", str(out[label])])
        assert res.exit_code == 0, res.output
    out["other"] = root / "other"
    res = runner.invoke(
        app,
        ["sweep", case, *vary[:-3], "--seed", "12", "--shard", "2/3", "--out", str(out["other"])],
    )
    assert res.exit_code == 0, res.output
    return out


def test_merged_shards_equal_the_whole_sweep_byte_for_byte(
    shards: dict[str, Path], tmp_path: Path
) -> None:
    merged = tmp_path / "merged"
    # given in any order
    res = runner.invoke(
        app,
        [
            "sweep",
            "merge",
            str(shards["3"]),
            str(shards["1"]),
            str(shards["2"]),
            "--out",
            str(merged),
        ],
    )
    assert res.exit_code == 0, res.output
    whole = (shards["whole"] / "sweep.csv").read_bytes()
    assert (merged / "sweep.csv").read_bytes() == whole
    assert len(whole.splitlines()) == 1 + 5
    import json

    meta = json.loads((merged / "sweep.json").read_text())
    assert meta["members"] == {"total": 5, "start": 0, "stop": 5, "shard": None}
    assert [m["shard"] for m in meta["merged_from"]] == ["1/3", "2/3", "3/3"]


def test_merge_refuses_a_missing_shard_and_another_sweep(
    shards: dict[str, Path], tmp_path: Path
) -> None:
    with pytest.raises(SweepOutputError, match=r"/3: members 1\.\.2 are missing"):
        merge([shards["1"], shards["3"]], tmp_path / "a")
    with pytest.raises(SweepOutputError, match=r"other: a different sweep"):
        merge([shards["1"], shards["other"], shards["3"]], tmp_path / "b")
    with pytest.raises(SweepOutputError, match=r"members 1\.\.2 are also in"):
        merge([shards["whole"], shards["2"]], tmp_path / "c")
    res = runner.invoke(app, ["sweep", "merge", str(shards["1"]), str(tmp_path)])
    assert res.exit_code == 2 and "no sweep.json" in res.output
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


def test_a_sharded_random_sweep_needs_a_seed() -> None:
    res = runner.invoke(
        app, ["sweep", "normal_pw", "--vary", "impact.speed=uniform:1:2:4", "--shard", "1/2"]
    )
    assert res.exit_code == 2 and "needs --seed" in res.output


def test_axis_spec_label_is_what_errors_begin_with() -> None:
    spec = AxisSpec("impact.angle", Values("values", (100.0,)), "x.toml: vary[0] (impact.angle)")
    with pytest.raises(SweepError, match=r"^x.toml: vary\[0\] \(impact.angle\): 100.0 deg"):
        make_sweep(variant("normal_pw"), [spec])


@pytest.mark.parametrize("path", sorted((CASES / "sweeps").glob("*.toml")), ids=lambda p: p.stem)
def test_the_bundled_sweep_files_load(path: Path) -> None:
    sweep = load_sweep_file(path)
    assert sweep.name == path.stem and sweep.total > 1
    assert not sweep.seed_drawn  # a bundled sweep gives the same members everywhere
    sweep.build(sweep.member(sweep.total - 1))
