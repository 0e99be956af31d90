"""`sandbox verify`: the runs behind docs/verification.md, each figure held to a target chosen
from the physics (sandbox/data/verification.yaml, written by hand) and to its record, the last
figure measured (docs/verification.json, written by `sandbox verify --write`); docs/verification-guide.md.
"""

from __future__ import annotations

import datetime as _dt
import difflib
import json
import math
import os
import platform
import re
import shlex
import subprocess
import tempfile
import time
from dataclasses import dataclass, replace
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parent.parent
REGISTRY = Path(__file__).resolve().parent / "data" / "verification.yaml"
FIGURES = REPO / "docs" / "verification.json"
FORMS = ("below", "within", "above")
BETTER = ("lower", "higher", "any")  # a record-only figure: which way is better
NOISE_FLOOR = 1e-9  # relative: a deterministic f64 CPU figure repeats to far better than this


class TargetMissed(Exception):
    """A figure outside its target: raised by the guarding tests' target check alone, so that an
    expected failure (a missed target) names an exception nothing else raises."""


class RecordWorse(AssertionError):
    """A figure worse than its record by more than its measured run-to-run noise."""


@dataclass(frozen=True)
class Target:
    """What the method must reach: the figure below `bound`, within `bound` of the reference,
    or above `bound`."""

    form: str
    bound: float

    def meets(self, value: float, reference: float) -> bool:
        if not math.isfinite(value):
            return False
        if self.form == "below":
            return value < self.bound
        if self.form == "above":
            return value > self.bound
        return abs(value - reference) <= self.bound

    def text(self, reference: float) -> str:
        if self.form == "within":
            return f"|v - {reference:g}| <= {self.bound:g}"
        return f"{'<' if self.form == 'below' else '>'} {self.bound:g}"


@dataclass(frozen=True)
class Check:
    """One figure of a run: its reference (nan for none), its target (None for a record-only
    figure, whose `better` says which way is better) and, from the record, the figure last
    measured, its run-to-run noise and a worse figure's accepted reason. `metric` may be "a/b",
    the ratio of two metrics."""

    metric: str
    reference: float
    source: str
    target: Target | None
    basis: str
    better: str = "lower"
    figure: float = math.nan
    noise: float = math.nan
    accepted: dict | None = None

    @property
    def record_only(self) -> bool:
        return self.target is None

    def value(self, metrics: dict) -> float:
        if "/" in self.metric:
            a, b = self.metric.split("/")
            return float(metrics[a]) / float(metrics[b])
        return float(metrics[self.metric])

    def read(self, metrics: dict) -> float:
        """The value, or nan where the run did not report it."""
        try:
            return self.value(metrics)
        except (KeyError, TypeError, ValueError, ZeroDivisionError):
            return math.nan

    def meets(self, value: float) -> bool | None:
        """Whether the value meets the target (None for a record-only figure)."""
        if self.target is None:
            return None
        return self.target.meets(value, self.reference)

    def badness(self, value: float) -> float:
        """How far from good a value is, in the direction the target (or `better`) gives."""
        form = self.target.form if self.target else self.better
        if form == "within":
            return abs(value - self.reference)
        return -value if form in ("above", "higher") else value

    def tolerance(self) -> float:
        """The run-to-run noise the ratchet allows: the record's measured noise, at least
        NOISE_FLOOR of the figure."""
        floor = NOISE_FLOOR * abs(self.figure)
        return max(self.noise, floor) if math.isfinite(self.noise) else floor

    def worse(self, value: float) -> bool:
        """Whether a fresh value falls behind the record (no record: never); for a figure
        that is better neither way, any change beyond the noise."""
        if not math.isfinite(self.figure):
            return False
        if not math.isfinite(value):
            return True
        if self.better == "any" and self.target is None:
            return abs(value - self.figure) > self.tolerance()
        return self.badness(value) > self.badness(self.figure) + self.tolerance()


@dataclass(frozen=True)
class Entry:
    name: str
    table: str  # the page's section
    scene: str
    sets: tuple[str, ...]
    checks: tuple[Check, ...]
    test: str  # the node id of the guarding test
    tier: str  # "fast" or "verification"
    quick: bool = False  # in `sandbox verify --quick`
    note: str = ""

    @property
    def command(self) -> str:
        return " ".join(
            ["sandbox run", self.scene]
            + [f"--set {shlex.quote(s) if any(c.isspace() for c in s) else s}" for s in self.sets]
        )

    def check(self, metric: str) -> Check:
        for c in self.checks:
            if c.metric == metric:
                return c
        raise KeyError(
            f"{self.name} has no check of {metric!r} ({', '.join(c.metric for c in self.checks)})"
        )


class RegistryError(ValueError):
    """A registry file that does not read: one line naming the file, the key path and what was
    expected."""


def _target(spec, where: str) -> Target:
    if not isinstance(spec, dict) or len(spec) != 1:
        raise RegistryError(f"{where}: expected one of {{{', '.join(FORMS)}: NUMBER}}")
    ((form, bound),) = spec.items()
    if form not in FORMS or isinstance(bound, bool) or not isinstance(bound, (int, float)):
        raise RegistryError(f"{where}: expected one of {{{', '.join(FORMS)}: NUMBER}}")
    return Target(form, float(bound))


def _check(spec, defaults: dict, where: str) -> Check:
    if isinstance(spec, str):
        spec = {"metric": spec}
    if not isinstance(spec, dict) or not isinstance(spec.get("metric"), str):
        raise RegistryError(f"{where}: expected a metric's name or {{metric: NAME, ...}}")
    metric = spec["metric"]
    known = defaults.get(metric)
    if known is None:
        raise RegistryError(f"{where}: metric {metric!r} is not under metrics:")
    own = dict(known, **{k: v for k, v in spec.items() if k != "metric"})
    if "record" in spec:  # an entry's record-only figure drops its metric's target
        own.pop("target", None)
    if "target" in spec:
        own.pop("record", None)
    ref = own.get("reference")
    if "target" in own:
        if not isinstance(ref, (int, float)) or isinstance(ref, bool):
            raise RegistryError(f"{where}.reference: expected a number for a figure with a target")
        target, better = _target(own["target"], f"{where}.target"), "lower"
    elif own.get("record") in BETTER:
        target, better = None, own["record"]
    else:
        raise RegistryError(
            f"{where}: expected a target ({', '.join(FORMS)}) or record: {' | '.join(BETTER)}"
        )
    for key in ("source", "basis"):
        if not isinstance(own.get(key), str) or not own[key].strip():
            raise RegistryError(f"{where}.{key}: expected a sentence")
    return Check(
        metric,
        float(ref) if isinstance(ref, (int, float)) else math.nan,
        own["source"],
        target,
        own["basis"],
        better,
    )


def load_registry(path: Path = REGISTRY) -> tuple[Entry, ...]:
    """The entries of a registry file, each check with its reference and target resolved from
    the file's `metrics:` and the entry's own overrides (no figures: those are the record's)."""
    try:
        data = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as err:
        raise RegistryError(f"{path}: expected a YAML registry ({err})") from None
    if not isinstance(data, dict) or not isinstance(data.get("entries"), list):
        raise RegistryError(f"{path}: expected the keys metrics: and entries:")
    defaults = data.get("metrics") or {}
    out = []
    for i, spec in enumerate(data["entries"]):
        where = f"{path}: entries[{i}]"
        if not isinstance(spec, dict):
            raise RegistryError(f"{where}: expected a mapping")
        for key in ("name", "table", "scene", "test", "tier"):
            if not isinstance(spec.get(key), str):
                raise RegistryError(f"{where}.{key}: expected a string")
        if spec["tier"] not in TIERS:
            raise RegistryError(f"{where}.tier: expected one of {', '.join(TIERS)}")
        checks = spec.get("checks")
        if not isinstance(checks, list) or not checks:
            raise RegistryError(f"{where}.checks: expected a list of metrics")
        out.append(
            Entry(
                spec["name"],
                spec["table"],
                spec["scene"],
                tuple(str(s) for s in spec.get("sets") or ()),
                tuple(_check(c, defaults, f"{where}.checks[{j}]") for j, c in enumerate(checks)),
                spec["test"],
                spec["tier"],
                bool(spec.get("quick", False)),
                str(spec.get("note", "")),
            )
        )
    return tuple(out)


TIERS = ("fast", "verification")


def _one_names(command: str) -> str:
    """A command with every anti-locking method named by its one name (model.METHOD_IN_USE:
    `anti_locking_method=cell` is the run `anti_locking_method=cell_average` is)."""
    from sandbox.model import METHOD_IN_USE

    def one(m: re.Match) -> str:
        return m.group(1) + METHOD_IN_USE.get(m.group(2), m.group(2))

    return re.sub(r"(--set anti_locking(?:_method)?=)([a-z_]+)", one, command)


def same_run(recorded: str | None, command: str) -> bool:
    """Whether a record of `recorded` is a record of `command`: the same command, or the same
    once the older method names a record was measured with are read as their one names."""
    return recorded is not None and _one_names(recorded) == _one_names(command)


def with_records(entries: tuple[Entry, ...], store: dict | None) -> tuple[Entry, ...]:
    """The registry with each check's figure, noise and accepted reason as the record holds
    them (nan where it has none, or where the record is of another command)."""
    records = (store or {}).get("records", {})
    out = []
    for e in entries:
        r = records.get(e.name)
        got = (
            {c["metric"]: c for c in r.get("checks", ())}
            if r and same_run(r.get("command"), e.command)
            else {}
        )
        checks = []
        for c in e.checks:
            rc = got.get(c.metric, {})
            v, n = rc.get("value"), rc.get("noise")
            checks.append(
                replace(
                    c,
                    figure=float(v) if isinstance(v, (int, float)) else math.nan,
                    noise=float(n) if isinstance(n, (int, float)) else math.nan,
                    accepted=rc.get("accepted"),
                )
            )
        out.append(replace(e, checks=tuple(checks)))
    return tuple(out)


def _stored(path: Path) -> dict | None:
    try:
        return json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return None


ENTRIES = with_records(load_registry(), _stored(FIGURES))


def entry(name: str) -> Entry:
    for e in ENTRIES:
        if e.name == name:
            return e
    raise KeyError(f"no verify entry {name!r}{_did_you_mean(name)}")


def judge(e: Entry, metrics: dict) -> list[tuple[Check, float, bool | None, bool]]:
    """Each check of the entry on these metrics: (check, value, meets its target (None for a
    record-only figure), worse than its record)."""
    out = []
    for c in e.checks:
        v = c.read(metrics)
        out.append((c, v, c.meets(v), c.worse(v)))
    return out


def missed_line(name: str, c: Check, v: float) -> str:
    return (
        f"{name}: {c.metric} = {_fmt(v)} misses its target {c.target.text(c.reference)} ({c.basis})"
    )


def worse_line(name: str, c: Check, v: float) -> str:
    return (
        f"{name}: {c.metric} = {_fmt(v)} is worse than its record {_fmt(c.figure)} "
        f"(noise {c.tolerance():.2g}); a worse figure is recorded only with "
        "`sandbox verify --only NAME --write docs/verification.md --accept 'WHY'`"
    )


def _did_you_mean(name: str) -> str:
    match = difflib.get_close_matches(name, [e.name for e in ENTRIES], n=1, cutoff=0.6)
    return f" (did you mean {match[0]!r}?)" if match else ""


def select(only: list[str] | None, quick: bool) -> tuple[list[Entry], str | None]:
    """The entries to run, or the one line for a name not in the registry (exit 2)."""
    if only:
        names = [e.name for e in ENTRIES]
        bad = [n for n in only if n not in names]
        if bad:
            return [], (
                f"--only: expected the name of a verify entry, found {bad[0]!r}"
                f"{_did_you_mean(bad[0])} (`sandbox verify --list` lists them)"
            )
        return [e for e in ENTRIES if e.name in only], None
    return [e for e in ENTRIES if e.quick or not quick], None


# --- running ---------------------------------------------------------------------------------
def measure(name: str, out_dir: Path | None = None, arch: str = "cpu"):
    """Run an entry's scene with its `--set`s: the RunResult (status, message, metrics). The
    guarding tests call this, so that a test runs the very command its page row names."""
    from sandbox.runner import run
    from sandbox.scenario import load_scenario

    e = entry(name)
    return run(load_scenario(e.scene, list(e.sets)), out_dir, arch=arch, keep_history=False)


def run_entry(e: Entry, out_dir: Path, arch: str = "cpu") -> dict:
    """One entry's run, its metrics read back from the summary.json it wrote."""
    t0 = time.perf_counter()
    res = measure(e.name, out_dir, arch)
    wall = time.perf_counter() - t0
    return record(e, json.loads((Path(out_dir) / "summary.json").read_text()), res.message, wall)


def record(e: Entry, summary: dict, message: str = "", wall_s: float = math.nan) -> dict:
    """What the page and its store keep of a run: status, steps, precision and each check's
    value (its pass is judged again against the registry whenever the page is written)."""
    rec = {
        "name": e.name,
        "command": e.command,
        "status": summary["status"],
        "message": message,
        "wall_s": wall_s,
        "steps": summary["steps"],
        "precision": summary["scenario"]["numerics"]["precision"],
        "checks": [],
    }
    for c in e.checks:
        v = c.read(summary["metrics"])
        rec["checks"].append({"metric": c.metric, "value": v, "passes": c.meets(v)})
    return rec


def git_commit(root: Path = REPO) -> str:
    """The commit measured (with "+ uncommitted changes" where the tree differs), or unknown."""
    try:
        head = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, timeout=10
        )
        if head.returncode != 0:
            return "unknown"
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=root,
            capture_output=True,
            text=True,
            timeout=10,
        )
        return head.stdout.strip() + (" + uncommitted changes" if dirty.stdout.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def _verdict(passes) -> str:
    return {True: "met", False: "MISSED", None: "record"}[passes]


def run_all(
    entries: list[Entry], out: Path | None = None, arch: str = "cpu", log=print
) -> list[dict]:
    records = []
    with tempfile.TemporaryDirectory(prefix="sandbox_verify_") as tmp:
        for e in entries:
            folder = (out if out is not None else Path(tmp)) / e.name
            rec = run_entry(e, folder, arch)
            records.append(rec)
            log(
                f"{e.name}: {rec['status']}, "
                + ", ".join(
                    f"{c['metric']} {_fmt(c['value'])} ({_verdict(c['passes'])})"
                    for c in rec["checks"]
                )
                + f" ({rec['wall_s']:.1f} s)"
            )
    return records


def _fmt(x: float) -> str:
    if not math.isfinite(x):
        return str(x)
    if 0 < abs(x - 1) < 1e-3:  # a ratio next to 1: the digits that differ
        return f"{x:.6g}"
    return f"{x:.4g}" if abs(x) >= 1e-3 or x == 0 else f"{x:.2e}"


def cpu(text: str | None = None) -> dict:
    """The processor a figure was measured on: its model (from /proc/cpuinfo, or `text` in its
    format), physical cores and logical CPUs, so that two machines' runs can be told apart."""
    model, cores = "", set()
    if text is None:
        try:
            text = Path("/proc/cpuinfo").read_text()
        except OSError:
            text = ""
    phys = core = None
    for line in text.splitlines():
        key, _, value = (part.strip() for part in line.partition(":"))
        if key == "model name" and not model:
            model = value
        elif key == "physical id":
            phys = value
        elif key == "core id":
            core = value
            cores.add((phys, core))
    return {
        "model": model or platform.processor() or platform.machine(),
        "cores": len(cores) or os.cpu_count(),
        "threads": os.cpu_count(),
    }


def _cores() -> str:
    threads = os.environ.get("SANDBOX_THREADS")
    c = cpu()
    return f"{c['model']}, {c['cores']} cores, {c['threads']} threads" + (
        f" (SANDBOX_THREADS={threads})" if threads else ""
    )


def session(
    quick: bool,
    only: list[str] | None,
    runs: int,
    wall_s: float,
    commit: str | None = None,
    scope: str | None = None,
) -> dict:
    """Where, when and on what one `sandbox verify` measured (each record names its session);
    `scope` says what ran where another command (bench, lesson) words it its own way."""
    scope = scope or (
        "--only " + " ".join(only) if only else "--quick" if quick else "every entry, full size"
    )
    return {
        "date": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "commit": commit or git_commit(),
        "machine": f"{platform.platform()}, {_cores()}, Python {platform.python_version()}",
        "scope": scope,
        "runs": runs,
        "wall_s": wall_s,
    }


def ratchet(
    stored: dict | None,
    records: list[dict],
    commit: str,
    accept: str | None = None,
) -> tuple[list[dict], list[str]]:
    """The records a write may keep, and a line for each figure worse than its stored record.
    A record with a worse figure is kept out (the stored one stays) unless `accept` gives the
    sentence why, which the worse figure's record then carries with the previous figure and the
    commit; a better or equal figure replaces its record and keeps its measured noise."""
    by = {e.name: e for e in with_records(load_registry(), stored)}
    kept, lines = [], []
    for r in records:
        e = by[r["name"]]
        worse = []
        checks = []
        for rc in r["checks"]:
            c = e.check(rc["metric"])
            new = dict(rc)
            if math.isfinite(c.noise):
                new["noise"] = c.noise
            if c.worse(rc["value"]):
                worse.append(worse_line(e.name, c, rc["value"]))
                new["accepted"] = {"previous": c.figure, "commit": commit, "why": accept or ""}
            elif (
                c.accepted
                and math.isfinite(c.figure)
                and not c.badness(rc["value"]) < (c.badness(c.figure) - c.tolerance())
            ):
                new["accepted"] = c.accepted  # the same worse figure, measured again
            checks.append(new)
        if worse and not accept:
            lines += [w + " (not recorded)" for w in worse]
            continue
        lines += [w + f" (recorded: {accept})" for w in worse]
        kept.append(dict(r, checks=checks))
    return kept, lines


def merge(stored: dict | None, records: list[dict], run: dict) -> dict:
    """The page's store with this run's records in place of the same entries' older ones. A
    stored record whose entry is gone from the registry, or whose command has changed since
    (other `--set`s: another run), is dropped; sessions no record names any more go too."""
    by = {e.name: e for e in ENTRIES}
    return merge_store(
        stored, records, run, list(by), lambda name, r: same_run(r.get("command"), by[name].command)
    )


def with_noise(store: dict, other: dict) -> dict:
    """The store with each figure's run-to-run noise measured against a second run of the same
    commands (`other`, a store of another build: SANDBOX_OPT_LEVEL=0, the tests' own): twice
    their difference, at least NOISE_FLOOR of the figure."""
    out = json.loads(json.dumps(store))
    theirs = other.get("records", {})
    for name, r in out.get("records", {}).items():
        o = theirs.get(name)
        if not o or not same_run(o.get("command"), r.get("command")):
            continue
        ov = {c["metric"]: c.get("value") for c in o.get("checks", ())}
        for c in r.get("checks", ()):
            a, b = c.get("value"), ov.get(c["metric"])
            if isinstance(a, (int, float)) and isinstance(b, (int, float)):
                if math.isfinite(a) and math.isfinite(b):
                    c["noise"] = max(2.0 * abs(a - b), NOISE_FLOOR * abs(a))
    return out


def merge_store(
    stored: dict | None,
    records: list[dict],
    run: dict,
    names: list[str],
    stands=lambda name, record: True,
) -> dict:
    """A page's store ({"sessions", "records"}) with `records` (each with its "name") in place
    of the older records of the same names, under a new session `run`. `names` are every name
    a page has, in its order: a stored record of another name is dropped, and so is one for
    which stands(name, record) is false; sessions no record names any more go too. Used by
    `sandbox verify --write` and `sandbox lesson all --write`."""
    stored = stored or {"sessions": {}, "records": {}}
    sessions = dict(stored.get("sessions", {}))
    sid = str(1 + max((int(k) for k in sessions), default=0))
    sessions[sid] = run
    known = set(names)
    kept = {n: r for n, r in stored.get("records", {}).items() if n in known and stands(n, r)}
    for r in records:
        kept[r["name"]] = dict(r, session=sid)
    used = {r["session"] for r in kept.values()}
    return {
        "sessions": {k: v for k, v in sessions.items() if k in used},
        "records": {n: kept[n] for n in names if n in kept},
    }


def session_lines(sessions: dict) -> list[str]:
    """A page's list of the runs behind it: date, commit, machine and scope of each."""
    return [
        f"- run {sid}: {ss['date']}, commit {ss['commit']}, {ss['machine']}; "
        f"scope: {ss['scope']} ({ss['runs']} runs, {ss['wall_s']:.0f} s)"
        for sid, ss in sessions.items()
    ]


def store_path(page_path: Path) -> Path:
    """The records behind a page: beside it, the same name with .json."""
    return Path(page_path).with_suffix(".json")


def load_store(page_path: Path) -> dict | None:
    return _stored(store_path(page_path))


def _cell(text: str) -> str:
    return text.replace("|", "\\|")  # a table cell's bar


def page(store: dict, command: str = "sandbox verify --write docs/verification.md") -> str:
    """The page: what was run, on what, every figure's record beside its reference, its target
    and its test; the missed targets first, and the figures without a target apart."""
    records, sessions = store["records"], store["sessions"]
    entries = with_records(load_registry(), store)
    precisions = sorted({r["precision"] for r in records.values()})
    missed, accepted, unmeasured = [], [], []
    for e in entries:
        for c in e.checks:
            if not math.isfinite(c.figure):
                unmeasured.append(f"{e.name} {c.metric}")
            elif c.meets(c.figure) is False:
                missed.append(
                    f"- {e.name}, {c.metric}: {_fmt(c.figure)} against "
                    f"{c.target.text(c.reference)} ({c.basis})"
                )
            if c.accepted:
                a = c.accepted
                accepted.append(
                    f"- {e.name}, {c.metric}: {_fmt(c.figure)}, worse than "
                    f"{_fmt(a.get('previous', math.nan))}, recorded at {a.get('commit', '?')}: "
                    f"{a.get('why', '')}"
                )
    lines = [
        "# Verification: the figures, their targets and their records",
        "",
        f"Written by `{command}` from the registry (sandbox/data/verification.yaml: each "
        "figure's reference and the target the method must reach, chosen from the physics) "
        "and the records (the .json of the same name beside this page: the figures last "
        "measured). [How to read and run it](verification-guide.md).",
        "",
        f"- precision: {', '.join(precisions) or 'none measured'}",
        f"- entries: {len(entries)}, measured {len(records)}",
        f"- targets missed: {len(missed)}",
        "",
    ]
    if missed:
        lines += ["## Missed targets", "", *missed, ""]
    if accepted:
        lines += ["## Figures recorded worse than before, and why", "", *accepted, ""]
    if unmeasured:
        lines += ["Not measured yet: " + ", ".join(unmeasured) + ".", ""]
    lines += ["The runs behind this page:", ""]
    lines += session_lines(sessions)
    lines += [
        "",
        "Each row: the command a user types, the metric read from that run's summary.json, its "
        "record (the figure last measured) and that figure's run-to-run noise, the reference, "
        "the target, whether the record meets it, and the guarding test's node id and tier "
        "(fast: `pytest`; verification: `pytest -m verification`). A test fails when a fresh "
        "figure is worse than its record by more than the noise; where the record misses its "
        "target the test is an expected failure that names the target.",
        "",
    ]
    for table in dict.fromkeys(e.table for e in entries):
        rows = [e for e in entries if e.table == table and any(c.target for c in e.checks)]
        if not rows:
            continue
        lines += [
            f"## {table}",
            "",
            "| entry | command | metric | record | noise | reference | target | meets | "
            "test (tier) | run |",
            "|---|---|---|---|---|---|---|---|---|---|",
        ]
        for e in rows:
            r = records.get(e.name)
            first = True
            for c in e.checks:
                if c.record_only:
                    continue
                shown = _fmt(c.figure) if math.isfinite(c.figure) else "not measured"
                noise = f"{c.tolerance():.1g}" if math.isfinite(c.figure) else ""
                meets = {True: "yes", False: "MISSED", None: ""}[
                    c.meets(c.figure) if math.isfinite(c.figure) else None
                ]
                if r is not None and r["status"] != "ok" and meets:
                    meets += f" ({r['status']})"
                lines.append(
                    f"| {e.name if first else ''} | {('`' + e.command + '`') if first else ''}"
                    f" | {c.metric} | {shown} | {noise} | {_cell(f'{c.reference:g}: {c.source}')}"
                    f" | {_cell(c.target.text(c.reference))}: {_cell(c.basis)} | {meets} | "
                    f"{('`' + e.test + '` (' + e.tier + ')') if first else ''} | "
                    f"{r['session'] if first and r else ''} |"
                )
                first = False
        lines.append("")
        lines += [f"- {e.name}: {e.note}." for e in rows if e.note]
        lines.append("")
    only = [(e, c) for e in entries for c in e.checks if c.record_only]
    if only:
        lines += [
            "## Figures without a target (record only)",
            "",
            "No analytic or experimental reference: each is held to its record alone (`any`: a "
            "change either way beyond the noise fails; `lower` or `higher`: which way is better).",
            "",
            "| entry | command | metric | record | noise | better | what it is | test (tier) "
            "| run |",
            "|---|---|---|---|---|---|---|---|---|",
        ]
        for e, c in only:
            r = records.get(e.name)
            shown = _fmt(c.figure) if math.isfinite(c.figure) else "not measured"
            noise = f"{c.tolerance():.1g}" if math.isfinite(c.figure) else ""
            lines.append(
                f"| {e.name} | `{e.command}` | {c.metric} | {shown} | {noise} | {c.better} | "
                f"{_cell(c.source)}: {_cell(c.basis)} | `{e.test}` ({e.tier}) | "
                f"{r['session'] if r else ''} |"
            )
        lines.append("")
    timed = [(n, r) for n, r in records.items() if math.isfinite(r.get("wall_s", math.nan))]
    lines += [
        "Run seconds of each entry (the machine of its run, the runs one after another): "
        + ", ".join(f"{n} {r['wall_s']:.0f}" for n, r in timed)
        + ".",
        "",
    ]
    return "\n".join(lines)


def verify(
    quick: bool = False,
    only: list[str] | None = None,
    write: Path | None = None,
    out: Path | None = None,
    arch: str = "cpu",
    log=print,
    accept: str | None = None,
) -> tuple[list[dict], str, list[str]]:
    """Run the selected entries and judge them against their targets and their records (the
    store beside `write`, else docs/verification.json); with `write`, merge the records the
    ratchet lets through into that store and write it and the page, each whole. Returns the
    records, the page and a line for each missed target or worse figure."""
    from sandbox import atomic

    entries, problem = select(only, quick)
    if problem:
        raise ValueError(problem)
    stored = load_store(write) if write is not None else _stored(FIGURES)
    commit = git_commit()  # the code measured is the code at the start
    t0 = time.perf_counter()
    records = run_all(entries, out, arch, log)
    kept, lines = ratchet(stored, records, commit, accept)
    for r in records:  # a target is the registry's, whatever the record
        e = entry(r["name"])
        for rc in r["checks"]:
            if rc["passes"] is False:
                lines.append(missed_line(e.name, e.check(rc["metric"]), rc["value"]))
    run = session(quick, only, len(records), time.perf_counter() - t0, commit)
    store = merge(stored if write is not None else None, kept, run)
    command = "sandbox verify" + (f" --write {write}" if write is not None else "")
    text = page(store, command)
    if write is not None:
        atomic.write_text(store_path(write), json.dumps(store, indent=1) + "\n")
        atomic.write_text(write, text)
    return records, text, lines


def rewrite_page(write: Path, noise_from: Path | None = None) -> str:
    """The page again from the records beside it (PAGE with .json), nothing run; with
    `noise_from`, each figure's noise measured against that second store first. ValueError (one
    line) when there are no records to read."""
    from sandbox import atomic

    store = load_store(write)
    if not isinstance(store, dict) or not {"records", "sessions"} <= set(store):
        raise ValueError(
            f"{store_path(write)}: expected the records of a `sandbox verify "
            f"--write {write}` run, found none that can be read"
        )
    if noise_from is not None:
        other = _stored(noise_from)
        if not isinstance(other, dict) or "records" not in other:
            raise ValueError(f"{noise_from}: expected the records of a second run, found none")
        store = with_noise(store, other)
        atomic.write_text(store_path(write), json.dumps(store, indent=1) + "\n")
    text = page(store, f"sandbox verify --write {write}")
    atomic.write_text(write, text)
    return text
