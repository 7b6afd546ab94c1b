"""Shared helpers: bundled cases as dicts, variants of them, and runs."""

from __future__ import annotations

import functools
import math
import os
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import pytest
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from refmodel import analytic
from refmodel.case.fields import sphere_mass
from refmodel.case.files import parse_case
from refmodel.case.model import Case
from refmodel.integrate.results import Result
from refmodel.integrate.runner import run_case
from refmodel.study.expect import needs_trace

ROOT = Path(__file__).resolve().parent.parent
CASES = ROOT / "cases"


def case_dict(name: str) -> dict[str, Any]:
    """A bundled case as a plain mapping, to be varied by a test."""
    with open(CASES / f"{name}.toml", "rb") as fh:
        return tomllib.load(fh)


def variant(name: str, **changes: Any) -> Case:
    """A bundled case with dotted-path changes, e.g. ``**{"contact.settings.useForceLimit": "on"}``.

    A path ending in ``[k]`` indexes a list; the value ``None`` deletes the key. A
    changed case drops the file's ``[[expect]]`` entries, which hold for it unchanged."""
    data = case_dict(name)  # read afresh: changed in place
    if changes and not any(path.startswith("expect") for path in changes):
        data.pop("expect", None)
    for path, value in changes.items():
        node: Any = data
        parts = path.split(".")
        for part in parts[:-1]:
            node = _step(node, part)
        last = parts[-1]
        if value is None:
            del node[last]
        else:
            node[last] = value
    return parse_case(data, name)


def _step(node: Any, part: str) -> Any:
    if part.endswith("]"):
        key, index = part[:-1].split("[")
        return node[key][int(index)]
    return node.setdefault(part, {})


#: a change to a case mapping, made in place
Mutation = Callable[[dict[str, Any]], None]


def _node(data: dict[str, Any], path: str) -> tuple[Any, str | int]:
    """The container holding the last part of dotted ``path`` ('particles.0.type')."""
    parts = path.split(".")
    node: Any = data
    for part in parts[:-1]:
        node = node[int(part)] if isinstance(node, list) else node.setdefault(part, {})
    last = parts[-1]
    return node, int(last) if isinstance(node, list) else last


def put(path: str, value: Any) -> Mutation:
    """Sets the entry at dotted ``path`` ('materials.1.poissonsRatio') to ``value``."""

    def mutate(data: dict[str, Any]) -> None:
        node, key = _node(data, path)
        node[key] = value

    return mutate


def drop(path: str) -> Mutation:
    """Deletes the entry at dotted ``path`` ('interactions.1-2')."""

    def mutate(data: dict[str, Any]) -> None:
        node, key = _node(data, path)
        del node[key]

    return mutate


@functools.cache
def run_named(name: str) -> Result:
    """A bundled case, run once per test process (tests only read the result), with
    the diagnostics, and every step's state where an ``[[expect]]`` entry of the case
    needs it (refmodel.study.expect.needs_trace: the run ``attrition expect`` checks)."""
    case = variant(name)
    return run_case(case, diagnostics=True, trace=needs_trace(case))


#: Every bundled case by name (the stems of cases/*.toml), sorted.
BUNDLED = sorted(path.stem for path in CASES.glob("*.toml"))
#: The bundled cases with one or two bodies.
FEW_BODIES = [name for name in BUNDLED if len(variant(name).bodies) <= 2]


def initial_momentum(
    case: Case, mass: Callable[[float, float], float] = sphere_mass
) -> tuple[NDArray[np.float64], float]:
    """Total momentum (kg m/s) of the case's bodies at the start and its scale, the sum
    of m |v|; ``mass(diameter, density)`` gives each body's mass."""
    m = np.array([mass(b.diameter, b.density) for b in case.bodies])
    v = np.array([b.velocity for b in case.bodies])
    return (m[:, None] * v).sum(axis=0), float(np.sum(m * np.linalg.norm(v, axis=1)))


def hertz_inputs(case: Case) -> tuple[float, float, float]:
    """(m*, R*, Y*) of a two-body case (two spheres, or a sphere and its first wall),
    from the case alone, by refmodel.analytic."""
    p = case.bodies[0]
    mi = analytic.sphere_mass(p.diameter, p.density)
    mat_i = case.material(p.type)
    if len(case.bodies) == 2:
        q = case.bodies[1]
        mat_j = case.material(q.type)
        m_eff = analytic.effective(mi, analytic.sphere_mass(q.diameter, q.density))
        r_eff = analytic.effective(p.radius, q.radius)
    else:
        mat_j = case.material(case.walls[0].type)
        m_eff, r_eff = mi, p.radius
    y_eff = analytic.youngs_eff(
        mat_i.youngs_modulus, mat_i.poissons_ratio, mat_j.youngs_modulus, mat_j.poissons_ratio
    )
    return m_eff, r_eff, y_eff


def approx(expected: Any, rel: float = 0.0, abs: float = 0.0) -> Any:  # noqa: A002
    """pytest.approx without its default absolute tolerance of 1e-12, which would
    accept anything for the tiny fractions, masses and radii of these scenes."""
    return pytest.approx(expected, rel=rel, abs=abs)


class Touch(NamedTuple):
    """The first contact of a two-body case, from free flight (:func:`free_flight_contact`)."""

    step: int | None  # None: at a step's end, where round-off decides the step
    u: float  # m/s, the normal relative speed the model sees at that step


def free_flight_contact(case: Case) -> Touch:
    """The first step k >= 1 at which the two bodies of ``case`` (two spheres, or a sphere
    and its first wall) touch, and the normal relative speed u (m/s) the model sees
    there, from the case's initial state alone.

    Nothing acts before the first contact but gravity, and velocity Verlet is exact for
    a constant acceleration: x(k) = x0 + v0 k dt + g (k dt)^2 / 2. The forces of step k
    are evaluated at x(k) with the half-step velocity v0 + g (k - 1/2) dt, and u is its
    component along the normal at x(k) (docs/model.md, R1; a wall moves only within its
    plane). Touching is a gap below zero. Where the touch is within 1e-6 of a step of a
    step's end, round-off (and LIGGGHTS' strict or inclusive test) decides the step:
    the step is then None, and u is given only if both steps give it."""
    dt, g = case.simulation.timestep, np.array(case.simulation.gravity)
    p = case.bodies[0]
    x0, v0 = np.array(p.position), np.array(p.velocity)
    if len(case.bodies) == 2:  # the first body relative to the second: no gravity
        q = case.bodies[1]
        x0, v0, g = x0 - np.array(q.position), v0 - np.array(q.velocity), np.zeros(3)
        reach = p.radius + q.radius

        def gap(x: NDArray[np.float64]) -> float:
            return float(np.linalg.norm(x)) - reach

        def normal(x: NDArray[np.float64]) -> NDArray[np.float64]:
            return x / np.linalg.norm(x)
    else:
        wall = case.walls[0]
        axis = wall.axis
        x0[axis] -= wall.offset

        def gap(x: NDArray[np.float64]) -> float:
            return abs(float(x[axis])) - p.radius

        def normal(x: NDArray[np.float64]) -> NDArray[np.float64]:
            return np.eye(3)[axis]

    def at(k: int) -> tuple[float, float]:
        """(gap, u) at step k."""
        x = x0 + v0 * (k * dt) + 0.5 * g * (k * dt) ** 2
        return gap(x), abs(float((v0 + g * ((k - 0.5) * dt)) @ normal(x)))

    before, _ = at(0)
    assert before > 0.0, "the bodies touch at the start"
    for k in range(1, case.simulation.steps + 1):
        now, u = at(k)
        if now <= 0.0:
            edge = 1e-6 * (before - now)
            if -now > edge and before > edge:
                return Touch(k, u)
            other = at(k + 1 if -now <= edge else k - 1)[1]
            assert k > 1 and other == pytest.approx(u, rel=1e-15, abs=0.0), "u depends on the step"
            return Touch(None, u)
        before = now
    raise AssertionError("the bodies do not touch within the run")


def mechanical_energy(result: Result, n: int) -> float:
    """Kinetic + rotational + gravitational energy (J) of sample n (compensated sums
    over the bodies), plus the elastic normal energy of every touching contact (Hertz
    8/15 Y* sqrt(R*) delta^(5/2), Hooke kn delta^2 / 2). The tangential springs' energy
    is left out: it is >= 0 and zero at the start, so leaving it out can only lower
    the sum."""
    s, scene = result.samples, result.scene
    p, w, y_eff = scene.particles, scene.walls, scene.tables.youngs_eff
    m, r, x, v, omega = s.mass[n], s.radius[n], s.x[n], s.v[n], s.omega[n]
    total = 0.5 * math.fsum(m * np.einsum("ij,ij->i", v, v))
    total += 0.5 * math.fsum(0.4 * m * r**2 * np.einsum("ij,ij->i", omega, omega))
    total -= math.fsum(m * (x @ scene.gravity))
    hooke = scene.case.contact.normal == "hooke"
    vc = scene.tables.characteristic_velocity

    def elastic(delta: float, r_eff: float, m_eff: float, y: float) -> float:
        # one contact at a time: NumPy's vectorised power rounds unlike the scalar one
        if hooke:
            return 0.5 * float(analytic.hooke_stiffness(m_eff, r_eff, y, vc)) * delta**2
        return 8.0 / 15.0 * y * math.sqrt(r_eff) * delta**2.5

    terms = []
    if p.n > 1:
        pairs = cKDTree(x).query_pairs(2.0 * float(r.max()), output_type="ndarray")
        a, b = pairs[:, 0], pairs[:, 1]
        # a coarse filter; each near pair's overlap is then taken as a scalar
        near = r[a] + r[b] - np.linalg.norm(x[a] - x[b], axis=1) > -1e-9 * (r[a] + r[b])
        for i, j in zip(a[near].tolist(), b[near].tolist(), strict=True):
            delta = float(r[i] + r[j] - float(np.linalg.norm(x[i] - x[j])))
            if delta > 0.0:
                r_eff, m_eff = r[i] * r[j] / (r[i] + r[j]), m[i] * m[j] / (m[i] + m[j])
                terms.append(elastic(delta, r_eff, m_eff, float(y_eff[p.type[i], p.type[j]])))
    for k in range(w.n):
        depth = r - np.abs(x[:, w.axis[k]] - w.offset[k])
        for i in np.flatnonzero(depth > 0.0).tolist():
            terms.append(elastic(float(depth[i]), r[i], m[i], float(y_eff[p.type[i], w.type[k]])))
    total += math.fsum(terms)
    return total


def random_contact(rng: np.random.Generator) -> dict[str, float | str]:
    """A random POST /v1/wear body: forces and speeds of either sign, each limit
    switched on or off at random (the draws in a fixed order, for seeded runs)."""
    on = rng.random(3) < 0.5
    return {
        "normalForce": float(rng.normal(0, 5)),
        "slidingDistance": float(rng.random() * 1e-2),
        "impactSpeed": float(rng.normal(0, 3)),
        "density": float(rng.uniform(500, 8000)),
        "diameter": float(rng.uniform(1e-4, 1e-2)),
        "abrasiveWearSeverity": float(rng.random() * 1e-2),
        "erosiveWearSeverity": float(rng.random() * 1e-5),
        "attritionSoFar": float(rng.random() * 0.01),
        "useVelocityLimit": "on" if on[0] else "off",
        "velocityLimit": float(rng.random() * 3),
        "useForceLimit": "on" if on[1] else "off",
        "forceLimit": float(rng.random() * 5),
        "useAttritionLimit": "on" if on[2] else "off",
        "attritionLimit": float(rng.random() * 0.02),
    }


def limits_hit(ref: Any) -> dict[str, bool]:
    """The ``limits`` object of a wear answer, from the kernel's result ``ref``."""
    return {
        "velocity": bool(ref.velocity_limited),
        "force": bool(ref.force_limited),
        "attrition": bool(ref.attrition_limited),
    }


def kernel_answer(c: dict[str, Any]) -> dict[str, object]:
    """What POST /v1/wear must answer for contact ``c``: the kernel's own numbers."""
    from refmodel.wear.laws import wear_batch

    def on(key: str) -> bool:
        return c.get(key) == "on"

    ref = wear_batch(
        normal_force=c["normalForce"],
        sliding_distance=c["slidingDistance"],
        impact_speed=c["impactSpeed"],
        density=c["density"],
        diameter=c["diameter"],
        abrasive_severity=c["abrasiveWearSeverity"],
        erosive_severity=c["erosiveWearSeverity"],
        attrition_so_far=c["attritionSoFar"],
        velocity_limit=c["velocityLimit"] if on("useVelocityLimit") else None,
        force_limit=c["forceLimit"] if on("useForceLimit") else None,
        attrition_limit=c["attritionLimit"] if on("useAttritionLimit") else None,
    )
    return {
        "xi_abrasive": float(ref.xi_abrasive),
        "xi_erosive": float(ref.xi_erosive),
        "attrition": float(ref.attrition),
        "limits": limits_hit(ref),
    }


def required_engine(
    binary: str | None,
    missing: str,
    installs: str = "installs and builds it",
    also_ci: bool = False,
) -> str:
    """``binary``; if absent, a failure with REQUIRE_LIGGGHTS=1 (as in CI), and with CI
    set too if ``also_ci``, else a skip. ``installs``: what make setup does about it."""
    if binary is None:
        if also_ci and os.environ.get("CI"):
            pytest.fail(f"{missing}; make setup {installs}")
        if os.environ.get("REQUIRE_LIGGGHTS") == "1":
            pytest.fail(f"REQUIRE_LIGGGHTS=1 but {missing}; make setup {installs}")
        switch = "CI or REQUIRE_LIGGGHTS=1" if also_ci else "REQUIRE_LIGGGHTS=1"
        pytest.skip(f"{missing} (set {switch} to make this a failure)")
    return binary


def planted_engine(wrapper: Path, real: str, condition: str, new_line: str) -> Path:
    """Writes ``wrapper``, an executable that edits the input script it is given (``-in
    FILE``) and then runs ``real`` with the same arguments: every line for which the
    Python expression ``condition`` (of ``line`` and ``words``, its words) holds becomes
    the expression ``new_line`` (printed to stderr, "planted: ...")."""
    wrapper.write_text(
        f"""#!/bin/bash
set -eu
args=("$@")
for ((i = 0; i < ${{#args[@]}} - 1; i++)); do
  if [ "${{args[i]}}" = "-in" ]; then
    python3 - "${{args[i + 1]}}" <<'PY'
import sys
path = sys.argv[1]
lines = open(path).read().splitlines()
for i, line in enumerate(lines):
    words = line.split()
    if {condition}:
        lines[i] = {new_line}
        print("planted:", lines[i], file=sys.stderr)
open(path, "w").write("\\n".join(lines) + "\\n")
PY
  fi
done
exec "{real}" "$@"
"""
    )
    wrapper.chmod(0o755)
    return wrapper


@pytest.fixture(scope="session")
def liggghts() -> str:
    """The stock LIGGGHTS binary."""
    from harness.engines.liggghts.engine import find_liggghts

    return required_engine(find_liggghts(), "no LIGGGHTS binary was found")


@pytest.fixture(scope="session")
def liggghts_attrition() -> str:
    """The add-on launcher built by make setup (build/addon/liggghts-attrition)."""
    from harness.engines.liggghts.engine import find_addon

    return required_engine(find_addon(), "build/addon/liggghts-attrition is missing")


@pytest.fixture(scope="session")
def lammps() -> str:
    """The LAMMPS binary (``lmp``, Debian's lammps; or ``$LAMMPS``)."""
    from harness.engines.lammps.engine import find_lammps

    return required_engine(
        find_lammps(), "no LAMMPS binary (lmp) was found", "installs Debian's lammps"
    )


# --- A real server on loopback (test_page.py, test_service_e2e.py) -------------------------
# (appended below the helpers above, which stay as they were: hence the late import)
from collections.abc import Iterator  # noqa: E402

from service.process import ServerError, ServerProcess, start_server  # noqa: E402

#: ATTRITION_MAX_BODY_BYTES of the live server: small, so that a 413 is cheap to provoke
LIVE_MAX_BODY_BYTES = 64 * 1024


class LiveServer:
    """``attrition serve`` in a subprocess on 127.0.0.1 (service.process); its log
    (stderr) goes to a file."""

    def __init__(self, server: ServerProcess, max_body_bytes: int) -> None:
        self.server = server
        self.max_body_bytes = max_body_bytes
        self.port = server.port
        self.url = server.url

    def stderr(self) -> str:
        return self.server.log()

    def stop(self, timeout: float = 10.0) -> int:
        """SIGTERM (uvicorn's graceful shutdown), SIGKILL after ``timeout`` s; the exit code."""
        return self.server.stop(timeout)


def start_live_server(
    workdir: Path, attempts: int = 3, max_body_bytes: int = LIVE_MAX_BODY_BYTES
) -> LiveServer:
    """A ready server; a new port is tried if another process took the probed one. Its
    own "running on" log line is awaited first, so that another server on the same port
    cannot pass for it."""
    import sys

    def command(port: int) -> list[str]:
        return [
            sys.executable,
            "-c",
            "from attrition.cli import main; main()",
            "serve",
            "--host",
            "127.0.0.1",
            "--port",
            str(port),
        ]

    try:
        server = start_server(
            command,
            workdir,
            env={"ATTRITION_MAX_BODY_BYTES": str(max_body_bytes)},
            ready_line="running on {url}",
            timeout=30.0,
            attempts=attempts,
        )
    except ServerError as err:
        pytest.fail(f"the live server: {err}")
    return LiveServer(server, max_body_bytes)


@pytest.fixture(scope="module")
def live_server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[LiveServer]:
    """A real uvicorn process serving the app on loopback, stopped after the module."""
    server = start_live_server(tmp_path_factory.mktemp("live_server"))
    try:
        yield server
    finally:
        server.stop()


# --- Headless Chromium through Selenium (test_page.py, test_notebooks.py) -----------------
from typing import NoReturn  # noqa: E402

CHROMIUM = Path("/usr/bin/chromium")
CHROMEDRIVER = Path("/usr/bin/chromedriver")
FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-proxy-server",
    "--window-size=1280,1600",
)
BROWSER_WAIT = 15.0  # s, for a page to load


def _missing(reason: str) -> NoReturn:
    """Chromium is part of make setup: a failure in CI, else a skip."""
    required_engine(None, reason, "installs chromium and chromium-driver", also_ci=True)
    raise AssertionError("unreachable: required_engine(None, ...) fails or skips")


@pytest.fixture(scope="module")
def browser(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Any]:
    """Headless Chromium driven by chromedriver, one a module, offline (no Selenium
    Manager, no proxy, no background networking); missing: see ``_missing``."""
    absent = [str(p) for p in (CHROMIUM, CHROMEDRIVER) if not os.access(p, os.X_OK)]
    if absent:
        _missing(f"{' and '.join(absent)} missing")
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        _missing("selenium is not installed")
    profile = tmp_path_factory.mktemp("chromium")
    options = webdriver.ChromeOptions()
    options.binary_location = str(CHROMIUM)
    for flag in FLAGS:
        options.add_argument(flag)
    options.add_argument(f"--user-data-dir={profile / 'profile'}")
    # the console, read by the impact view's tests (driver.get_log("browser"))
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    # the driver's path is given, so Selenium Manager is not run; SE_OFFLINE keeps it
    # off the network should a later selenium run it anyway
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("SE_OFFLINE", "true")
        service = Service(
            executable_path=str(CHROMEDRIVER), log_output=str(profile / "chromedriver.log")
        )
        driver = webdriver.Chrome(service=service, options=options)
    driver.set_page_load_timeout(BROWSER_WAIT)
    try:
        yield driver
    finally:
        driver.quit()
