"""What the guarding tests of the verify registry share: run an entry's own command, fail where a
figure falls behind its record, and note each missed target; tests/conftest.py raises
TargetMissed at the test's end for the notes, which a strict expected failure names."""

import functools

from sandbox import verify

MISSED: list[str] = []  # this test's missed targets (tests/conftest.py clears and raises them)
CURRENT: list[str] = []  # the running test's node id (set by tests/conftest.py)


def assert_passes(name: str, metrics: dict) -> None:
    """No figure of the entry is worse than its record (a RecordWorse); each missed target is
    noted for the test's end where this test guards the entry (a comparison that runs another
    test's entry holds it to its record only)."""
    e = verify.entry(name)
    guards = not CURRENT or CURRENT[0] == e.test
    worse = []
    for c, v, meets, is_worse in verify.judge(e, metrics):
        if is_worse:
            worse.append(verify.worse_line(name, c, v))
        if meets is False and guards:
            MISSED.append(verify.missed_line(name, c, v))
    if worse:
        raise verify.RecordWorse("\n".join(worse))


@functools.lru_cache(maxsize=None)
def _measured(name: str) -> tuple[str, str, dict]:
    # one run per entry and process: two tests that compare with the same run share it
    res = verify.measure(name)
    return res.status, res.message, res.metrics


def checked(name: str) -> dict:
    """Run the entry (its scene and `--set`s) and judge every figure; its metrics."""
    status, message, metrics = _measured(name)
    assert status == "ok", (name, message)
    assert_passes(name, metrics)
    return dict(metrics)


def expected_misses() -> dict[str, list[str]]:
    """The node ids of the tests whose entries' records miss a target, each with those lines:
    tests/conftest.py marks them strict expected failures raising TargetMissed."""
    out: dict[str, list[str]] = {}
    for e in verify.ENTRIES:
        for c in e.checks:
            if c.meets(c.figure) is False:
                out.setdefault(e.test, []).append(verify.missed_line(e.name, c, c.figure))
    return out
