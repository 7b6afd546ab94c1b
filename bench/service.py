"""The HTTP service under load, side by side with a bare FastAPI baseline.

1. ``POST /v1/wear`` (one contact) under ``wrk`` (8 connections, 2 threads,
   ``--latency``) against uvicorn with 2 workers, interleaved round by round with
   bench/bare_app.py (same request model, constant answer, no work) so that the
   machine's noise hits both: requests/s, p50 and p99 of each, ours / bare.
2. ``POST /v1/wear/batch`` with 100,000 contacts end to end (the client builds the
   JSON, posts it over loopback to one uvicorn worker and parses the answer), median
   of several runs, and the parts of it measured in-process with the service's own
   functions: decoding and validating the body, the kernel, encoding the answer.

Figures go to stdout (Markdown) and out/bench/service.json.
"""

from __future__ import annotations

import http.client
import json
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import orjson

from bench import kernel
from service.examples import LIMITED
from service.process import ServerProcess, start_server
from service.routes.wear import compute, decode_batch, encode_batch

OURS = ["service.app:create_app", "--factory"]
BARE = ["bench.bare_app:app"]

#: wrk settings of the single-contact load (the targets are stated at these)
CONNECTIONS, THREADS, WORKERS = 8, 2, 2
ROUNDS, SECONDS = 5, 3  # short rounds, often swapped: the noise hits both alike
BATCH_N, BATCH_RUNS = 100_000, 7
#: targets
MIN_RATIO, MAX_P99_MS, MAX_BATCH_MS = 0.70, 5.0, 300.0

#: one contact with every limit on, so that every stage of the laws runs
SINGLE = LIMITED


# ---------------------------------------------------------------- wrk and its output

_UNITS = {"us": 1e-3, "ms": 1.0, "s": 1e3, "m": 60e3}
_LATENCY = re.compile(r"^\s*(50|75|90|99)(?:\.0+)?%\s+([0-9.]+)(us|ms|s|m)\s*$", re.M)
_RPS = re.compile(r"^Requests/sec:\s+([0-9.]+)", re.M)
_TOTAL = re.compile(r"^\s*(\d+) requests in ([0-9.]+)(us|ms|s|m)", re.M)
_NON_2XX = re.compile(r"Non-2xx or 3xx responses:\s+(\d+)")
_ERRORS = re.compile(r"Socket errors: connect (\d+), read (\d+), write (\d+), timeout (\d+)")


def parse_wrk(text: str) -> dict[str, float]:
    """requests/s, p50/p75/p90/p99 (ms), request count and error counts of one
    ``wrk --latency`` run's output. Raises ValueError naming what is missing."""
    rps = _RPS.search(text)
    total = _TOTAL.search(text)
    percentiles = {f"p{m[1]}_ms": float(m[2]) * _UNITS[m[3]] for m in _LATENCY.finditer(text)}
    if rps is None or total is None or not {"p50_ms", "p99_ms"} <= set(percentiles):
        raise ValueError(f"not the output of wrk --latency (no Requests/sec or 50%/99%):\n{text}")
    non_2xx = _NON_2XX.search(text)
    errors = _ERRORS.search(text)
    return {
        "requests_per_s": float(rps[1]),
        **percentiles,
        "requests": float(total[1]),
        "non_2xx": float(non_2xx[1]) if non_2xx else 0.0,
        "socket_errors": float(sum(int(v) for v in errors.groups())) if errors else 0.0,
    }


def lua_script(body: dict[str, Any]) -> str:
    """The wrk script that POSTs ``body`` as JSON on every request."""
    text = json.dumps(body)
    assert "]]" not in text  # the Lua long string below must not end early
    return (
        'wrk.method = "POST"\n'
        'wrk.headers["Content-Type"] = "application/json"\n'
        f"wrk.body = [[{text}]]\n"
    )


def run_wrk(url: str, script: Path, seconds: float) -> dict[str, float]:
    """One wrk run against ``url``; refuses a run with errors or non-2xx answers."""
    cmd = [
        "wrk",
        f"-t{THREADS}",
        f"-c{CONNECTIONS}",
        f"-d{seconds:g}s",
        "--latency",
        "--timeout",
        "5s",
        "-s",
        str(script),
        url,
    ]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=seconds + 30)
    if done.returncode != 0:
        raise RuntimeError(f"wrk failed ({done.returncode}): {done.stderr or done.stdout}")
    figures = parse_wrk(done.stdout)
    if figures["non_2xx"] or figures["socket_errors"]:
        raise RuntimeError(f"wrk saw errors against {url}:\n{done.stdout}")
    return figures


# ---------------------------------------------------------------- uvicorn servers


def _request(
    port: int, method: str, path: str, body: bytes | None = None, timeout: float = 30.0
) -> tuple[int, bytes]:
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=timeout)
    try:
        headers = {"Content-Type": "application/json"} if body is not None else {}
        conn.request(method, path, body=body, headers=headers)
        response = conn.getresponse()
        return response.status, response.read()
    finally:
        conn.close()


def cpu_seconds(pid: int) -> float:
    """CPU time (user + system, s) used so far by process ``pid`` and its children that
    are still running (uvicorn's workers), from /proc."""
    tick = os.sysconf("SC_CLK_TCK")

    def stat(p: str) -> list[str]:
        text = Path(f"/proc/{p}/stat").read_text()
        return text[text.rindex(")") + 2 :].split()  # fields from the 3rd (state) on

    total = 0.0
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            fields = stat(entry)
        except (OSError, ValueError):
            continue  # gone meanwhile
        if int(entry) == pid or int(fields[1]) == pid:  # fields[1]: the parent's pid
            total += (int(fields[11]) + int(fields[12])) / tick  # utime, stime
    return total


@contextmanager
def uvicorn_server(
    app: list[str], workers: int, deadline_s: float = 60.0
) -> Iterator[ServerProcess]:
    """Serve ``app`` (uvicorn's arguments) on 127.0.0.1 at a free port with ``workers``
    processes (service.process); yields it once ``/healthz`` answers (every worker up),
    and always stops the server, its workers with it."""

    def command(port: int) -> list[str]:
        return [
            sys.executable,
            "-m",
            "uvicorn",
            *app,
            "--host",
            "127.0.0.1",
            "--port",
            str(port),
            "--workers",
            str(workers),
            "--no-access-log",
            "--log-level",
            "info",
        ]

    with tempfile.TemporaryDirectory(prefix="bench-server-") as tmp:
        # several answers: a worker still starting gets none
        server = start_server(
            command,
            Path(tmp),
            ready_line="running on {url}",
            timeout=deadline_s,
            answers=2 * workers,
        )
        try:
            time.sleep(1.0 if workers > 1 else 0.0)  # the last worker's start-up, off the clock
            yield server
        finally:
            server.stop()


# ---------------------------------------------------------------- 1. single contact


def run_single(rounds: int = ROUNDS, seconds: float = SECONDS) -> dict[str, Any]:
    """Interleaved wrk rounds against the bare app and ours (which goes first swaps
    every round), both served for the whole run (idle in the other's turn)."""
    if shutil.which("wrk") is None:
        raise SystemExit("wrk not found: apt-get install wrk (make apt installs it)")
    rows: list[dict[str, Any]] = []
    with tempfile.TemporaryDirectory() as tmp:
        script = Path(tmp) / "post.lua"
        script.write_text(lua_script(SINGLE))
        with uvicorn_server(BARE, WORKERS) as bare, uvicorn_server(OURS, WORKERS) as ours:
            servers = {"bare": bare, "ours": ours}
            urls = {name: f"http://127.0.0.1:{s.port}/v1/wear" for name, s in servers.items()}
            for name, server in servers.items():
                status, text = _request(
                    server.port, "POST", "/v1/wear", json.dumps(SINGLE).encode()
                )
                if status != 200 or set(json.loads(text)) != {
                    "xi_abrasive",
                    "xi_erosive",
                    "attrition",
                    "limits",
                }:
                    raise RuntimeError(f"{name} answered {status}: {text[:300]!r}")
                run_wrk(urls[name], script, 1.0)  # warm-up
            for k in range(rounds):
                for name in ("bare", "ours") if k % 2 == 0 else ("ours", "bare"):
                    print(f"  wrk round {k + 1}/{rounds}: {name}", file=sys.stderr, flush=True)
                    cpu = cpu_seconds(servers[name].pid)
                    figures = run_wrk(urls[name], script, seconds)
                    # the server's own CPU a request: far less noisy than requests/s here
                    cpu_us = (cpu_seconds(servers[name].pid) - cpu) / figures["requests"] * 1e6
                    rows.append({"round": k + 1, "app": name, **figures, "server_cpu_us": cpu_us})
    return summarise_single(rows)


def summarise_single(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Medians over the rounds of each app, and ours / bare (requests/s per round)."""
    med = {
        app: {
            key: statistics.median(r[key] for r in rows if r["app"] == app)
            for key in ("requests_per_s", "p50_ms", "p99_ms", "server_cpu_us")
        }
        for app in ("bare", "ours")
    }
    by_round = {(r["round"], r["app"]): r for r in rows}
    ratios = [
        by_round[k, "ours"]["requests_per_s"] / by_round[k, "bare"]["requests_per_s"]
        for k in sorted({r["round"] for r in rows})
    ]
    return {
        "rows": rows,
        "median": med,
        "ratio_per_round": ratios,
        "ratio": statistics.median(ratios),
    }


# ---------------------------------------------------------------- 2. batch


#: the kernel benchmark's contacts under the API's field names
API_NAMES = {
    "normal_force": "normalForce",
    "sliding_distance": "slidingDistance",
    "impact_speed": "impactSpeed",
    "density": "density",
    "diameter": "diameter",
    "attrition_so_far": "attritionSoFar",
}


def batch_body(n: int = BATCH_N, seed: int = 0) -> dict[str, Any]:
    """A batch of ``n`` contacts as a client holds it, NumPy columns: the kernel
    benchmark's contacts (six columns), the severities and limits single numbers,
    every limit on."""
    columns = kernel.contacts(n, seed)
    return {
        **{api: columns[name] for name, api in API_NAMES.items()},
        "abrasiveWearSeverity": float(columns["abrasive_severity"][0]),
        "erosiveWearSeverity": float(columns["erosive_severity"][0]),
        "useVelocityLimit": "on",
        "velocityLimit": float(columns["velocity_limit"][0]),
        "useForceLimit": "on",
        "forceLimit": float(columns["force_limit"][0]),
        "useAttritionLimit": "on",
        "attritionLimit": float(columns["attrition_limit"][0]),
    }


def client_dumps(body: dict[str, Any]) -> bytes:
    """The client's JSON: orjson, which writes NumPy arrays directly."""
    return orjson.dumps(body, option=orjson.OPT_SERIALIZE_NUMPY)


def stdlib_dumps(body: dict[str, Any]) -> bytes:
    """The same JSON with the standard library (lists of Python floats)."""
    return json.dumps(
        {k: v.tolist() if isinstance(v, np.ndarray) else v for k, v in body.items()}
    ).encode()


def run_batch(n: int = BATCH_N, runs: int = BATCH_RUNS) -> dict[str, Any]:
    """End to end over loopback against one worker (the client with orjson), and the
    server's parts in-process with the route's own functions on the same body."""
    body = batch_body(n)
    ends: list[dict[str, float]] = []
    with uvicorn_server(OURS, 1) as server:
        for k in range(runs + 1):  # the first is a warm-up
            t0 = time.perf_counter()
            raw = client_dumps(body)
            t1 = time.perf_counter()
            status, answer = _request(server.port, "POST", "/v1/wear/batch", raw, timeout=120.0)
            t2 = time.perf_counter()
            got = orjson.loads(answer)
            t3 = time.perf_counter()
            if status != 200 or got["count"] != n:
                raise RuntimeError(f"batch answered {status}: {answer[:300]!r}")
            if k:
                ends.append(
                    {
                        "total_s": t3 - t0,
                        "build_s": t1 - t0,
                        "server_s": t2 - t1,
                        "parse_s": t3 - t2,
                    }
                )
            print(f"  batch run {k}/{runs}: {t3 - t0:.3f} s", file=sys.stderr, flush=True)
    raw = client_dumps(body)
    req = decode_batch(raw)
    out = compute(req)
    answer = encode_batch(out)
    parts = {
        "decode_validate_s": kernel.timed(lambda: decode_batch(raw), runs, statistics.median),
        "kernel_s": kernel.timed(lambda: compute(req), runs, statistics.median),
        "encode_s": kernel.timed(lambda: encode_batch(out), runs, statistics.median),
    }
    stdlib = {  # what a client with the standard library's json would spend instead
        "build_s": kernel.timed(lambda: stdlib_dumps(body), 3, statistics.median),
        "parse_s": kernel.timed(lambda: json.loads(answer), 3, statistics.median),
    }
    end = {key: statistics.median(e[key] for e in ends) for key in ends[0]}
    return {
        "contacts": n,
        "body_bytes": len(raw),
        "answer_bytes": len(answer),
        "runs": ends,
        "median": end,
        "parts": parts,
        "stdlib_client": stdlib,
    }


# ---------------------------------------------------------------- report


def run() -> dict[str, Any]:
    return {"single": run_single(), "batch": run_batch()}


def write_json(figures: dict[str, Any], path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    meta = {
        **machine(),
        "connections": CONNECTIONS,
        "wrk_threads": THREADS,
        "workers": WORKERS,
        "rounds": ROUNDS,
        "seconds": SECONDS,
        "targets": {"min_ratio": MIN_RATIO, "max_p99_ms": MAX_P99_MS, "max_batch_ms": MAX_BATCH_MS},
    }
    path.write_text(json.dumps({"machine": meta, **figures}, indent=2) + "\n")


def machine() -> dict[str, Any]:
    """What a benchmark's JSON says of the machine and when it ran."""
    return {
        "nproc": os.cpu_count(),
        "cpu": cpu_model(),
        "date_utc": time.strftime("%Y-%m-%d %H:%M", time.gmtime()),
        "load_average_1min": os.getloadavg()[0],  # a shared machine: how busy it was
    }


def cpu_model() -> str:
    """The CPU's model name as lscpu gives it (from /proc/cpuinfo)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "unknown"


def report(figures: dict[str, Any]) -> str:
    single, batch = figures["single"], figures["batch"]
    med = single["median"]
    lines = [
        f"### HTTP service: POST /v1/wear, one contact (wrk, {CONNECTIONS} connections, "
        f"{THREADS} threads, uvicorn {WORKERS} workers; median of {ROUNDS} interleaved "
        f"rounds of {SECONDS} s)",
        "",
        "| app | requests/s | p50 ms | p99 ms | server CPU us/request |",
        "| --- | --- | --- | --- | --- |",
    ]
    for app, label in (("bare", "bare FastAPI (same schema, no work)"), ("ours", "service")):
        m = med[app]
        lines.append(
            f"| {label} | {m['requests_per_s']:.0f} | {m['p50_ms']:.2f} "
            f"| {m['p99_ms']:.2f} | {m['server_cpu_us']:.0f} |"
        )
    per_round = ", ".join(f"{r:.2f}" for r in single["ratio_per_round"])
    ratio = {
        key: med["ours"][key] / med["bare"][key] for key in ("p50_ms", "p99_ms", "server_cpu_us")
    }
    lines += [
        f"| service / bare | {single['ratio']:.2f} | {ratio['p50_ms']:.2f} | "
        f"{ratio['p99_ms']:.2f} | {ratio['server_cpu_us']:.2f} |",
        "",
        f"Requests/s ratio per round: {per_round} (target >= {MIN_RATIO:.2f}); "
        f"service p99 {med['ours']['p99_ms']:.2f} ms (target < {MAX_P99_MS:g} ms). Server "
        "CPU: user + system time of uvicorn's processes over the round, a request.",
        "",
        f"### HTTP service: POST /v1/wear/batch, {batch['contacts']:,} contacts "
        f"({batch['body_bytes'] / 2**20:.1f} MiB body, {batch['answer_bytes'] / 2**20:.1f} MiB "
        "answer), one worker, median of "
        f"{len(batch['runs'])} runs",
        "",
        "| part | ms | share |",
        "| --- | --- | --- |",
    ]
    end = batch["median"]
    total = end["total_s"]
    parts = batch["parts"]
    server_rest = end["server_s"] - sum(parts.values())
    for label, s in (
        ("client: build the JSON body", end["build_s"]),
        ("server: decode + validate the body", parts["decode_validate_s"]),
        ("server: kernel (columns to arrays, wear_batch, checks)", parts["kernel_s"]),
        ("server: encode the answer", parts["encode_s"]),
        ("server: the rest (HTTP, loopback, framework)", server_rest),
        ("client: parse the answer", end["parse_s"]),
    ):
        lines.append(f"| {label} | {s * 1e3:.1f} | {s / total:.0%} |")
    json_s = end["build_s"] + parts["decode_validate_s"] + parts["encode_s"] + end["parse_s"]
    server_json = parts["decode_validate_s"] + parts["encode_s"]
    lines += [
        f"| **end to end** | **{total * 1e3:.1f}** | 100% |",
        "",
        f"Of the server's {end['server_s'] * 1e3:.0f} ms: JSON (decode, validate, encode) "
        f"{server_json / end['server_s']:.0%}, kernel {parts['kernel_s'] / end['server_s']:.0%}. "
        f"Of the end-to-end time: JSON on both sides {json_s / total:.0%}, kernel "
        f"{parts['kernel_s'] / total:.0%}; target < {MAX_BATCH_MS:g} ms. Server parts measured "
        "in-process with the service's own functions on the same body; the client uses "
        f"orjson (with the standard library's json it would spend "
        f"{batch['stdlib_client']['build_s'] * 1e3:.0f} ms building the body and "
        f"{batch['stdlib_client']['parse_s'] * 1e3:.0f} ms parsing the answer).",
    ]
    return "\n".join(lines)
