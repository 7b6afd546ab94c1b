"""The mutation check (``make mutants``): every defect planted by ``tests/mutants/*.toml``
must make the suite fail.

Each ``[[mutant]]`` names a file, an exact text ``old`` found exactly once in it, its
replacement ``new``, and the pytest node ids (``tests``) that must fail with the defect in
place. Each mutant runs in a throwaway copy of the checkout (its tracked and untracked,
not ignored, files; the working copy is never touched) with a thin virtual environment of
its own: its interpreter is Debian's, its site-packages only a ``.pth`` file that puts the
copy's root on the path and then the original ``.venv``'s site-packages (with their
``.pth`` files, the editable install's finder among them, which comes after the path
finder and so never serves a module the copy holds). Whatever the tests start, the
``attrition`` console script, a server, a notebook's kernel (started without
``PYTHONPATH``), imports the copy; :func:`self_check` proves it before any mutant runs.
``build/`` is a symlink to the original's, except for a mutant of the C++ add-on (a file
under ``harness/engines/liggghts/addon/``): its copy builds the add-on in its own
``build/addon`` (``make addon`` in the copy: the Makefile's cmake flags) and its tests run
that binary (``$LIGGGHTS_ATTRITION``, and the copy's ``find_addon`` is asked to prove it);
a failed build is a broken mutant. The baseline runs the add-on mutants' guards against
an unmutated add-on rebuilt the same way.

A mutant is caught when pytest exits 1 (a test failed or errored), survives when it
exits 0, and is broken on any other exit (collection error, no test collected) or a
timeout. Results: ``out/mutants/mutants.json`` and ``out/mutants/mutants.md``; exit 1
if any mutant survived or broke.

    .venv/bin/python tests/mutants/run.py [--only NAME] [--list] [--jobs 2]
"""

from __future__ import annotations

import argparse
import concurrent.futures
import json
import os
import re
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import threading
import time
import tomllib
from dataclasses import asdict, dataclass, replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
MUTANTS = ROOT / "tests" / "mutants"
OUT = ROOT / "out" / "mutants"
#: the keys of a [[mutant]] entry, all required
KEYS = ("name", "file", "old", "new", "tests", "why")
#: s, for one mutant's pytest run
TIMEOUT_S = 1200.0
#: the packages of the checkout that a subprocess must import from the copy
PACKAGES = ("refmodel", "harness", "service", "attrition", "bench", "notebooks")
#: a mutant of a file under here is C++: its copy builds the add-on itself
ADDON_DIR = "harness/engines/liggghts/addon/"
#: the add-on make addon builds, relative to the root (harness.engines.liggghts.engine)
ADDON_BINARY = Path("build") / "addon" / "liggghts-attrition"
#: s, for one build of the add-on (some 15 s alone; two mutants at a time share 2 cores)
BUILD_TIMEOUT_S = 900.0


@dataclass(frozen=True)
class Mutant:
    name: str
    file: str
    old: str
    new: str
    tests: tuple[str, ...]
    why: str
    source: str  # the .toml it comes from, relative to the root


@dataclass
class Outcome:
    name: str
    file: str
    status: str  # caught | survived | broken
    caught_by: list[str]
    seconds: float
    detail: str
    tests: list[str]
    source: str
    build_seconds: float | None = None  # the add-on's build in the copy (C++ mutants)


def load(folder: Path = MUTANTS) -> list[Mutant]:
    """Every [[mutant]] of ``folder/*.toml``, in file order; a malformed entry raises
    ValueError naming the file, the entry and the field."""
    mutants: list[Mutant] = []
    for path in sorted(folder.glob("*.toml")):
        rel = path.relative_to(ROOT).as_posix() if path.is_relative_to(ROOT) else str(path)
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
        extra = set(data) - {"mutant"}
        if extra:
            raise ValueError(f"{rel}: unknown top-level keys {sorted(extra)}")
        for i, entry in enumerate(data.get("mutant", [])):
            where = f"{rel}: mutant[{i}] ({entry.get('name', '?')!r})"
            missing = [k for k in KEYS if k not in entry]
            unknown = sorted(set(entry) - set(KEYS))
            if missing or unknown:
                raise ValueError(f"{where}: missing keys {missing}, unknown keys {unknown}")
            for key in ("name", "file", "old", "new", "why"):
                if not isinstance(entry[key], str):
                    raise ValueError(f"{where}: {key} must be a string")
            tests = entry["tests"]
            if not (isinstance(tests, list) and tests and all(isinstance(t, str) for t in tests)):
                raise ValueError(f"{where}: tests must be a non-empty list of pytest node ids")
            mutants.append(
                Mutant(
                    entry["name"],
                    entry["file"],
                    entry["old"],
                    entry["new"],
                    tuple(tests),
                    entry["why"],
                    rel,
                )
            )
    return mutants


def problems(mutants: list[Mutant], root: Path = ROOT) -> list[str]:
    """What is wrong with ``mutants`` against the checkout at ``root``, short of running
    them: names not unique, a file missing, ``old`` not found exactly once or equal to
    ``new``, a test file missing. (That each node id is collected is the test's job:
    tests/mutants/test_mutants_wellformed.py.)"""
    found: list[str] = []
    seen: dict[str, str] = {}
    for m in mutants:
        where = f"{m.source}: {m.name!r}"
        if not m.name.strip():
            found.append(f"{where}: an empty name")
        if m.name in seen:
            found.append(f"{where}: the name is also used in {seen[m.name]}")
        seen.setdefault(m.name, m.source)
        path = root / m.file
        if not path.is_file():
            found.append(f"{where}: no file {m.file}")
        else:
            count = path.read_text().count(m.old)
            if count != 1:
                found.append(f"{where}: old occurs {count} times in {m.file}, not once")
        if m.old == m.new or not m.old:
            found.append(f"{where}: old is empty or equal to new")
        for node in m.tests:
            test_file = node.split("::", 1)[0]
            if not (test_file.startswith("tests/") and (root / test_file).is_file()):
                found.append(f"{where}: {node!r} is not a node id in an existing test file")
    return found


def needs_addon(m: Mutant) -> bool:
    """Whether ``m`` plants its defect in the C++ add-on (its copy must build it)."""
    return m.file.startswith(ADDON_DIR)


def mutate(text: str, m: Mutant) -> str:
    """``text`` with the mutant's ``old`` replaced by ``new``; refused unless ``old``
    occurs exactly once."""
    count = text.count(m.old)
    if count != 1:
        raise ValueError(f"{m.name!r}: old occurs {count} times in {m.file}, not once")
    return text.replace(m.old, m.new)


# --- The copy ------------------------------------------------------------------------------


def checkout_files(root: Path = ROOT) -> list[str]:
    """The checkout's files as git sees them: tracked, and untracked but not ignored."""
    out = subprocess.run(
        ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
        cwd=root,
        capture_output=True,
        check=True,
    ).stdout.decode()
    return sorted({f for f in out.split("\0") if f and (root / f).is_file()})


def thin_venv(copy: Path, venv: Path) -> None:
    """``copy/.venv``: a virtual environment of Debian's interpreter whose only
    site-packages entry is a .pth file naming the copy's root, then ``venv``'s
    site-packages (processed as a site directory: its own .pth files run); ``bin/``
    holds ``venv``'s scripts with their interpreter line pointed at the thin one."""
    target = copy / ".venv"
    cfg = (venv / "pyvenv.cfg").read_text()
    (target / "bin").mkdir(parents=True)
    (target / "pyvenv.cfg").write_text(cfg)
    purelib = Path(sysconfig.get_path("purelib", vars={"base": str(venv)}))
    site = target / purelib.relative_to(venv)
    site.mkdir(parents=True)
    # a line that is a path is appended to sys.path; a line starting with "import" runs
    (site / "_mutant_copy.pth").write_text(
        f"{copy}\nimport site; site.addsitedir({str(purelib)!r})\n"
    )
    original = str(venv / "bin" / "python")
    python = target / "bin" / "python"
    for entry in sorted((venv / "bin").iterdir()):
        dest = target / "bin" / entry.name
        if entry.name.startswith("python"):
            os.symlink(os.path.realpath(entry), dest)
            continue
        head = entry.read_bytes()[:200] if entry.is_file() else b""
        if head.startswith(f"#!{original}".encode()):
            body = entry.read_text().split("\n", 1)[1]
            dest.write_text(f"#!{python}\n{body}")
            dest.chmod(0o755)
        else:
            os.symlink(entry, dest)


def make_copy(base: Path, m: Mutant | None, root: Path = ROOT, own_build: bool = False) -> Path:
    """A throwaway copy of the checkout under ``base`` with ``m`` planted (none: as it
    is), its own thin .venv and ``build`` linked to the original's (``own_build``: no
    ``build`` at all, for :func:`build_addon`)."""
    copy = Path(tempfile.mkdtemp(prefix="mutant-", dir=base))
    for rel in checkout_files(root):
        dest = copy / rel
        dest.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(root / rel, dest)
    if (root / "build").exists() and not own_build:
        os.symlink(root / "build", copy / "build")
    thin_venv(copy, root / ".venv")
    if m is not None:
        path = copy / m.file
        path.write_text(mutate(path.read_text(), m))
    return copy


def environment(copy: Path, addon: Path | None = None) -> dict[str, str]:
    """The tests' environment in ``copy``: this one's (REQUIRE_LIGGGHTS among it), the
    copy's root on PYTHONPATH, the thin .venv's bin first on PATH; with ``addon`` (the
    copy's own build), ``$LIGGGHTS_ATTRITION`` set to it, which ``find_addon`` takes
    before build/addon (so an add-on named by this environment cannot be run instead)."""
    env = {k: v for k, v in os.environ.items() if k not in ("VIRTUAL_ENV", "PYTHONHOME")}
    env["PYTHONPATH"] = str(copy)
    env["PATH"] = f"{copy / '.venv' / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    env["VIRTUAL_ENV"] = str(copy / ".venv")
    if addon is not None:
        env["LIGGGHTS_ATTRITION"] = str(addon)
    return env


def build_addon(copy: Path, timeout: float = BUILD_TIMEOUT_S) -> tuple[Path | None, float, str]:
    """``make addon`` in ``copy`` (the Makefile's own recipe and cmake flags, into the
    copy's build/addon), then the copy's ``find_addon`` asked, in the tests' environment,
    which binary the tests will run: it must be that one. The binary (None: the build
    failed, or another binary would run), the build's time (s) and, on failure, why."""
    start = time.perf_counter()
    binary = copy / ADDON_BINARY
    try:
        proc = subprocess.run(
            ["make", "--no-print-directory", "-C", str(copy), "addon"],
            env=environment(copy),
            capture_output=True,
            text=True,
            timeout=timeout,
        )
    except subprocess.TimeoutExpired:
        return None, time.perf_counter() - start, f"make addon timed out after {timeout:.0f} s"
    seconds = time.perf_counter() - start
    if proc.returncode != 0 or not binary.is_file():
        tail = "\n".join((proc.stdout + proc.stderr).strip().splitlines()[-15:])
        return None, seconds, f"make addon failed in the copy (exit {proc.returncode})\n{tail}"
    code = "from harness.engines.liggghts.engine import find_addon; print(find_addon())"
    ask = subprocess.run(
        [str(copy / ".venv" / "bin" / "python"), "-c", code],
        cwd=copy,
        env=environment(copy, binary),
        capture_output=True,
        text=True,
    )
    found = ask.stdout.strip()
    if ask.returncode != 0 or os.path.realpath(found) != os.path.realpath(binary):
        return None, seconds, f"the copy's tests would run {found!r}, not {binary}: {ask.stderr}"
    return binary, seconds, ""


def self_check(base: Path) -> str:
    """Proof that a copy's processes import the copy: its interpreter without PYTHONPATH
    (as a notebook's kernel starts) from another directory, and its ``attrition`` script,
    find every package of the checkout in the copy. Raises RuntimeError if not."""
    copy = make_copy(base, None)
    try:
        env = environment(copy)
        env.pop("PYTHONPATH")
        code = (  # a namespace package (notebooks) has a __path__, no __file__
            "import importlib, json; m = importlib.import_module; print(json.dumps("
            f"{{n: m(n).__file__ or list(m(n).__path__)[0] for n in {PACKAGES!r}}}))"
        )
        python = copy / ".venv" / "bin" / "python"
        out = subprocess.run(
            [str(python), "-c", code], cwd="/", env=env, capture_output=True, text=True
        )
        if out.returncode != 0:
            raise RuntimeError(f"the copy's interpreter failed: {out.stderr}")
        files = json.loads(out.stdout)
        outside = {n: f for n, f in files.items() if not str(f).startswith(str(copy))}
        script = (copy / ".venv" / "bin" / "attrition").read_text().splitlines()[0]
        if outside or script != f"#!{python}":
            raise RuntimeError(f"not imported from the copy {copy}: {outside}; {script}")
        return f"self-check: {', '.join(sorted(files))} import from the copy"
    finally:
        shutil.rmtree(copy, ignore_errors=True)


# --- Running -------------------------------------------------------------------------------

FAILED = re.compile(r"^(FAILED|ERROR) (\S+)")


def pytest_command(copy: Path, tests: list[str]) -> list[str]:
    return [
        str(copy / ".venv" / "bin" / "python"),
        "-m",
        "pytest",
        "-p",
        "no:cacheprovider",
        "-q",
        "-rfE",
        "--no-header",
        "-o",
        "console_output_style=classic",
        *tests,
    ]


def run_tests(
    copy: Path, tests: list[str], timeout: float, addon: Path | None = None
) -> tuple[int | None, str]:
    """pytest on ``tests`` in ``copy`` (with ``addon``: that add-on, :func:`environment`):
    its exit code (None: timed out) and its output."""
    try:
        proc = subprocess.run(
            pytest_command(copy, tests),
            cwd=copy,
            env=environment(copy, addon),
            capture_output=True,
            text=True,
            timeout=timeout,
        )
    except subprocess.TimeoutExpired as err:
        out = err.stdout.decode() if isinstance(err.stdout, bytes) else err.stdout or ""
        return None, out
    return proc.returncode, proc.stdout + proc.stderr


def failed_tests(output: str) -> list[str]:
    """The node ids of pytest's short summary (-rfE): the failed and the errored."""
    ids = [match.group(2) for line in output.splitlines() if (match := FAILED.match(line))]
    return list(dict.fromkeys(ids))


def run_one(m: Mutant, base: Path, timeout: float, keep: bool) -> Outcome:
    start = time.perf_counter()
    own_build = needs_addon(m)
    copy = make_copy(base, m, own_build=own_build)
    build_seconds: float | None = None
    try:
        addon, why = None, ""
        if own_build:
            addon, build_seconds, why = build_addon(copy)
        code, output = (None, "") if why else run_tests(copy, list(m.tests), timeout, addon)
    finally:
        if not keep:
            shutil.rmtree(copy, ignore_errors=True)
    seconds = time.perf_counter() - start
    tail = "\n".join(output.strip().splitlines()[-15:])
    if why:  # the add-on did not build (or would not be the one run): no test ran
        status, caught, tail = "broken", [], why
    elif code == 1:
        status, caught = "caught", failed_tests(output)
    elif code == 0:
        status, caught = "survived", []
    else:
        status, caught = "broken", []
        tail = ("timed out\n" if code is None else f"pytest exit {code}\n") + tail
    return Outcome(
        name=m.name,
        file=m.file,
        status=status,
        caught_by=caught,
        seconds=seconds,
        detail="" if status == "caught" else tail,
        tests=list(m.tests),
        source=m.source,
        build_seconds=build_seconds,
    )


def baseline(base: Path, mutants: list[Mutant], timeout: float) -> None:
    """Every guard test passes in an unmutated copy (else a catch would prove nothing):
    a Python mutant's with the original's build, a C++ mutant's against the add-on
    built unmutated in the copy as a mutant's copy builds it (so a catch is the
    defect's, not the rebuild's). Raises RuntimeError if not."""
    for own_build in (False, True):
        group = [m for m in mutants if needs_addon(m) == own_build]
        tests = list(dict.fromkeys(t for m in group for t in m.tests))
        if not tests:
            continue
        start = time.perf_counter()
        copy = make_copy(base, None, own_build=own_build)
        try:
            addon, built, why = build_addon(copy) if own_build else (None, 0.0, "")
            if why:
                raise RuntimeError(f"baseline: the unmutated add-on: {why}")
            code, output = run_tests(copy, tests, timeout, addon)
        finally:
            shutil.rmtree(copy, ignore_errors=True)
        what = "C++ mutants' guard" if own_build else "guard"
        if code != 0:
            tail = "\n".join(output.strip().splitlines()[-30:])
            raise RuntimeError(f"the {what} tests do not pass unmutated (exit {code}):\n{tail}")
        against = f"; built the add-on in the copy in {built:.0f} s" if own_build else ""
        print(
            f"baseline: {len(tests)} {what} tests pass unmutated"
            f" ({time.perf_counter() - start:.0f} s{against})",
            flush=True,
        )


def report(outcomes: list[Outcome], seconds: float) -> None:
    """out/mutants/mutants.json and mutants.md, each written at once."""
    sys.path.insert(0, str(ROOT))
    from refmodel.write import atomic_write, md_table

    OUT.mkdir(parents=True, exist_ok=True)
    counts = {s: sum(o.status == s for o in outcomes) for s in ("caught", "survived", "broken")}
    data = {
        "counts": counts,
        "seconds": round(seconds, 1),
        "mutants": [asdict(o) for o in outcomes],
    }
    atomic_write(OUT / "mutants.json", (json.dumps(data, indent=2) + "\n").encode())
    rows = [
        (
            o.name.replace("|", "\\|"),
            f"`{o.file}`",
            o.status,
            "<br>".join(f"`{t}`" for t in o.caught_by) or "-",
            f"{o.seconds:.0f} s"
            + ("" if o.build_seconds is None else f" (add-on built in {o.build_seconds:.0f} s)"),
        )
        for o in outcomes
    ]
    lines = [
        "# Mutation check",
        "",
        f"{counts['caught']} caught, {counts['survived']} survived, {counts['broken']} broken"
        f" of {len(outcomes)} planted defects; {seconds:.0f} s wall.",
        "",
        *md_table(("defect", "file", "status", "caught by", "time"), rows),
        "",
    ]
    atomic_write(OUT / "mutants.md", "\n".join(lines).encode())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", action="append", default=[], help="names containing this")
    parser.add_argument("--list", action="store_true", help="list the mutants and stop")
    parser.add_argument("--jobs", type=int, default=2, help="mutants run at once (2)")
    parser.add_argument("--timeout", type=float, default=TIMEOUT_S, help="s, a mutant")
    parser.add_argument(
        "--against",
        nargs="+",
        metavar="TEST",
        help="run these tests instead of each mutant's own (to find the tests that catch it)",
    )
    parser.add_argument("--keep", action="store_true", help="keep the copies (printed)")
    parser.add_argument(
        "--no-baseline", action="store_true", help="skip running the guards unmutated"
    )
    args = parser.parse_args(argv)
    mutants = load()
    found = problems(mutants)
    if found:
        print("malformed mutants:\n  " + "\n  ".join(found), file=sys.stderr)
        return 2
    if args.only:
        mutants = [m for m in mutants if any(s in m.name for s in args.only)]
    if args.list:
        for m in mutants:
            print(f"{m.name}  [{m.file}]  <- {', '.join(m.tests)}")
        return 0
    if not mutants:
        print("no mutant matches", file=sys.stderr)
        return 2
    if args.against:
        mutants = [replace(m, tests=tuple(args.against)) for m in mutants]
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="attrition-mutants-") as tmp:
        base = Path(tempfile.mkdtemp(prefix="attrition-mutants-")) if args.keep else Path(tmp)
        if args.keep:
            print(f"copies kept in {base}")
        try:
            print(self_check(base), flush=True)
            if not args.no_baseline:
                baseline(base, mutants, args.timeout)
        except RuntimeError as err:
            print(err, file=sys.stderr)
            return 2
        lock = threading.Lock()
        outcomes: dict[str, Outcome] = {}
        width = len(str(len(mutants)))
        with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
            futures = {pool.submit(run_one, m, base, args.timeout, args.keep): m for m in mutants}
            for future in concurrent.futures.as_completed(futures):
                o = future.result()
                outcomes[o.name] = o
                with lock:
                    n = len(outcomes)
                    by = ", ".join(o.caught_by) or "nothing failed"
                    built = (
                        ""
                        if o.build_seconds is None
                        else f"  (built the add-on in the copy: {o.build_seconds:.0f} s)"
                    )
                    print(
                        f"[{n:>{width}}/{len(mutants)}] {o.status:8} {o.seconds:5.0f} s  "
                        f"{o.name}  <- {by}{built}",
                        flush=True,
                    )
                    if o.status != "caught":
                        print("    " + o.detail.replace("\n", "\n    "), flush=True)
    ordered = [outcomes[m.name] for m in mutants]
    seconds = time.perf_counter() - start
    report(ordered, seconds)
    bad = [o for o in ordered if o.status != "caught"]
    print(
        f"{len(ordered) - len(bad)} of {len(ordered)} caught in {seconds:.0f} s; "
        f"{OUT.relative_to(ROOT)}/mutants.md"
    )
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
