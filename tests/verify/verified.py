"""What the guarding tests of sandbox/verify.py's entries share: run an entry's own command and
hold every figure of it to the registry's tolerance (so a test cannot drift from its page row)."""

import functools

from sandbox import verify


def assert_passes(name: str, metrics: dict) -> None:
    """Every check of the entry passes on these metrics (measured by the caller)."""
    problems = verify.failures(name, metrics)
    assert not problems, "\n".join(problems)


@functools.lru_cache(maxsize=None)
def _measured(name: str) -> tuple[str, str, dict]:
    # one run per entry and process: two tests that compare with the same run share it
    res = verify.measure(name)
    return res.status, res.message, res.metrics


def checked(name: str) -> dict:
    """Run the entry (its scene and `--set`s) and check every figure; its metrics."""
    status, message, metrics = _measured(name)
    assert status == "ok", (name, message)
    assert_passes(name, metrics)
    return dict(metrics)
