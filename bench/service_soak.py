"""The HTTP service under a long, bounded load: does its memory stay put, and does every
request get the answer it should?

One uvicorn process (one worker, so that its resident set is the server's) on
127.0.0.1 with the default settings; CLIENTS client processes, each with one keep-alive
connection, send WARMUP requests, then SOAK requests in all, from a fixed mix (MIX):
valid single contacts and batches, contacts and batches the service must refuse, a
body that is not JSON, and now and then the cheapest bundled case's simulation
(service/examples.py). The server's resident set (VmRSS, /proc) is read after the
warm-up, every SAMPLE_S during the soak and at its end.

An error is a valid request not answered 200, a request to refuse not answered with a
4xx, any 5xx, or a failed connection. Targets: no error, and a resident set at the end
less than MAX_GROWTH above the one after the warm-up.

Figures go to stdout (Markdown) and out/bench/service_soak.json.
"""

from __future__ import annotations

import http.client
import json
import multiprocessing
import threading
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from bench import kernel
from bench.service import OURS, batch_body, cpu_seconds, machine, uvicorn_server
from service.examples import SIMULATE

SOAK, WARMUP, CLIENTS = 50_000, 5_000, 2
SAMPLE_S = 0.5
BATCH = 100  # contacts a batch request
MAX_GROWTH = 0.10

#: requests of each kind in a cycle of the mix (the clients go round it)
MIX = {
    "contact": 700,
    "batch": 100,
    "contact_out_of_range": 50,
    "contact_missing_field": 50,
    "contact_missing_limit": 50,
    "batch_unequal_columns": 20,
    "batch_not_finite": 20,
    "not_json": 9,
    "simulate": 1,
}


@dataclass(frozen=True)
class Request:
    kind: str
    path: str
    body: bytes
    valid: bool  # answered 200; else refused with a 4xx


# ---------------------------------------------------------------- the mix


def _contact(columns: dict[str, np.ndarray], k: int, limits: bool) -> dict[str, Any]:
    """Contact ``k`` of the kernel benchmark's columns as a /v1/wear body; with
    ``limits`` every limit on."""
    c = {
        "normalForce": columns["normal_force"][k],
        "slidingDistance": columns["sliding_distance"][k],
        "impactSpeed": columns["impact_speed"][k],
        "density": columns["density"][k],
        "diameter": columns["diameter"][k],
        "abrasiveWearSeverity": columns["abrasive_severity"][k],
        "erosiveWearSeverity": columns["erosive_severity"][k],
        "attritionSoFar": columns["attrition_so_far"][k],
    }
    if limits:
        c.update(
            useVelocityLimit="on",
            velocityLimit=columns["velocity_limit"][k],
            useForceLimit="on",
            forceLimit=columns["force_limit"][k],
            useAttritionLimit="on",
            attritionLimit=columns["attrition_limit"][k],
        )
    return {key: float(v) if isinstance(v, np.floating) else v for key, v in c.items()}


def _batch(seed: int) -> dict[str, Any]:
    return {
        k: v.tolist() if isinstance(v, np.ndarray) else v
        for k, v in batch_body(BATCH, seed).items()
    }


def _dumps(body: Any) -> bytes:
    return json.dumps(body, allow_nan=True).encode()  # NaN: one of the refused kinds


def build(kind: str, k: int) -> Request:
    """The k-th request of ``kind`` (k varies the numbers)."""
    columns = kernel.contacts(1, seed=k)
    contact = _contact(columns, 0, limits=k % 2 == 0)
    if kind == "contact":
        return Request(kind, "/v1/wear", _dumps(contact), True)
    if kind == "contact_out_of_range":
        return Request(kind, "/v1/wear", _dumps({**contact, "density": -contact["density"]}), False)
    if kind == "contact_missing_field":
        bad = {key: v for key, v in contact.items() if key != "diameter"}
        return Request(kind, "/v1/wear", _dumps(bad), False)
    if kind == "contact_missing_limit":
        bad = {**contact, "useVelocityLimit": "on"}
        bad.pop("velocityLimit", None)
        return Request(kind, "/v1/wear", _dumps(bad), False)
    batch = _batch(k)
    if kind == "batch":
        return Request(kind, "/v1/wear/batch", _dumps(batch), True)
    if kind == "batch_unequal_columns":
        bad = {**batch, "impactSpeed": batch["impactSpeed"][:-1]}
        return Request(kind, "/v1/wear/batch", _dumps(bad), False)
    if kind == "batch_not_finite":
        bad = {**batch, "normalForce": [*batch["normalForce"][:-1], float("nan")]}
        return Request(kind, "/v1/wear/batch", _dumps(bad), False)
    if kind == "not_json":
        return Request(kind, "/v1/wear", _dumps(contact)[:-7], False)
    if kind == "simulate":
        body = next(iter(SIMULATE.values()))["value"]  # the cheapest sphere-wall case
        return Request(kind, "/v1/simulate", _dumps(body), True)
    raise ValueError(f"unknown kind {kind!r}")


def mix(seed: int = 0) -> list[Request]:
    """One cycle of the mix: MIX's counts of each kind, in a shuffled order."""
    requests = [build(kind, k) for kind, count in MIX.items() for k in range(count)]
    order = np.random.default_rng(seed).permutation(len(requests))
    return [requests[int(i)] for i in order]


# ---------------------------------------------------------------- clients


def client(port: int, n: int, start: int, seed: int = 0) -> dict[str, Any]:
    """Send ``n`` requests of the mix from its ``start``-th, one keep-alive connection;
    the answers by kind and status (0: a failed connection) and the wall time (s)."""
    requests = mix(seed)
    statuses: Counter[str] = Counter()
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=60.0)
    headers = {"Content-Type": "application/json"}
    t0 = time.perf_counter()
    for k in range(start, start + n):
        req = requests[k % len(requests)]
        try:
            conn.request("POST", req.path, body=req.body, headers=headers)
            response = conn.getresponse()
            response.read()
            status = response.status
        except (OSError, http.client.HTTPException):
            status = 0
            conn.close()  # http.client reconnects on the next request
        statuses[f"{req.kind} {status}"] += 1
    elapsed = time.perf_counter() - t0
    conn.close()
    return {"statuses": dict(statuses), "elapsed_s": elapsed}


def load(port: int, n: int, clients: int, offset: int) -> dict[str, Any]:
    """``n`` requests from ``clients`` processes at once, each from its own place in
    the mix; the answers summed, and the longest client's sending time (s)."""
    share = [n // clients + (1 if c < n % clients else 0) for c in range(clients)]
    cycle = sum(MIX.values())
    starts = [offset + c * cycle // clients for c in range(clients)]  # apart in the cycle
    ctx = multiprocessing.get_context("spawn")  # a clean interpreter, not a fork of ours
    with ProcessPoolExecutor(clients, mp_context=ctx) as pool:
        done = [pool.submit(client, port, m, s) for m, s in zip(share, starts, strict=True)]
        results = [f.result() for f in done]
    statuses: Counter[str] = Counter()
    for r in results:
        statuses.update(r["statuses"])
    return {"statuses": dict(statuses), "elapsed_s": max(r["elapsed_s"] for r in results)}


def classify(statuses: dict[str, int]) -> dict[str, int]:
    """The errors by kind: a valid request not answered 200, one to refuse not
    answered with a 4xx (a 5xx is both), a failed connection (status 0)."""
    valid = {r.kind: r.valid for r in (build(kind, 0) for kind in MIX)}
    errors: Counter[str] = Counter()
    for key, count in statuses.items():
        kind, status = key.rsplit(" ", 1)
        code = int(status)
        if code != 200 if valid[kind] else not 400 <= code < 500:
            errors[key] += count
    return dict(errors)


# ---------------------------------------------------------------- the server's memory


def rss_bytes(pid: int) -> int:
    """The resident set of process ``pid`` (VmRSS, bytes)."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) * 1024
    raise RuntimeError(f"no VmRSS for process {pid}")


class Sampler:
    """The resident set of ``pid`` every ``every`` s, on a thread, while in a ``with``."""

    def __init__(self, pid: int, every: float = SAMPLE_S) -> None:
        self.pid, self.every = pid, every
        self.samples: list[tuple[float, int]] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        t0 = time.perf_counter()
        while not self._stop.is_set():
            self.samples.append((time.perf_counter() - t0, rss_bytes(self.pid)))
            self._stop.wait(self.every)

    def __enter__(self) -> Sampler:
        self._thread.start()
        return self

    def __exit__(self, *_: object) -> None:
        self._stop.set()
        self._thread.join()


# ---------------------------------------------------------------- the run


def run(n: int = SOAK, warmup: int = WARMUP, clients: int = CLIENTS) -> dict[str, Any]:
    with uvicorn_server(OURS, 1) as server:
        warm = load(server.port, warmup, clients, offset=0)
        start = rss_bytes(server.pid)
        cpu = cpu_seconds(server.pid)
        with Sampler(server.pid) as sampler:
            soak = load(server.port, n, clients, offset=warmup)
        end = rss_bytes(server.pid)
        cpu_us = (cpu_seconds(server.pid) - cpu) / n * 1e6
    rss = [b for _, b in sampler.samples]
    return {
        "requests": n,
        "warmup_requests": warmup,
        "clients": clients,
        "statuses": soak["statuses"],
        "errors": classify(soak["statuses"]),
        "warmup_errors": classify(warm["statuses"]),
        "elapsed_s": soak["elapsed_s"],
        "requests_per_s": n / soak["elapsed_s"],
        "server_cpu_us": cpu_us,
        "rss_start_mib": start / 2**20,
        "rss_end_mib": end / 2**20,
        "rss_peak_mib": max([start, end, *rss]) / 2**20,
        "rss_growth": end / start - 1.0,
        "rss_samples": [(round(t, 2), b) for t, b in sampler.samples],
    }


def write_json(figures: dict[str, Any], path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    meta = {
        **machine(),
        "mix": MIX,
        "batch_contacts": BATCH,
        "targets": {"max_rss_growth": MAX_GROWTH, "errors": 0},
    }
    path.write_text(json.dumps({"machine": meta, **figures}, indent=2) + "\n")


def report(f: dict[str, Any]) -> str:
    by_kind: dict[str, Counter[int]] = {}
    for key, count in f["statuses"].items():
        kind, status = key.rsplit(" ", 1)
        by_kind.setdefault(kind, Counter())[int(status)] += count
    errors = sum(f["errors"].values())
    met = errors == 0 and f["rss_growth"] < MAX_GROWTH
    lines = [
        f"### HTTP service soak: {f['requests']:,} requests after {f['warmup_requests']:,} of "
        f"warm-up ({f['clients']} clients, one keep-alive connection each; uvicorn, 1 worker)",
        "",
        "| kind | path | requests | answers | wanted |",
        "| --- | --- | --- | --- | --- |",
    ]
    for kind in MIX:
        r = build(kind, 0)
        answers = ", ".join(f"{s}: {n}" for s, n in sorted(by_kind.get(kind, Counter()).items()))
        total = sum(by_kind.get(kind, Counter()).values())
        lines.append(
            f"| {kind} | {r.path} | {total:,} | {answers} | {'200' if r.valid else '4xx'} |"
        )
    lines += [
        "",
        "| figure | value |",
        "| --- | --- |",
        f"| errors (wrong answers, 5xx, failed connections) | {errors} |",
        f"| sending time (the longest client's) | {f['elapsed_s']:.1f} s |",
        f"| throughput | {f['requests_per_s']:.0f} requests/s |",
        f"| server CPU a request | {f['server_cpu_us']:.0f} us |",
        f"| resident set after the warm-up | {f['rss_start_mib']:.1f} MiB |",
        f"| resident set at the end | {f['rss_end_mib']:.1f} MiB |",
        f"| resident set, peak of the samples | {f['rss_peak_mib']:.1f} MiB |",
        f"| growth, end / after the warm-up | {f['rss_growth']:+.1%} |",
        "",
        f"Targets: no error, growth under {MAX_GROWTH:.0%}: {'met' if met else 'NOT met'}.",
    ]
    for label in ("errors", "warmup_errors"):
        if f[label]:
            lines.append(f"{label}: {f[label]}")
    return "\n".join(lines)
