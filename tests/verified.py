"""What the guarding tests of sandbox/verify.py's entries share: run an entry's own command and
hold every figure of it to the registry's tolerance (so a test cannot drift from its page row)."""
from sandbox import verify


def assert_passes(name: str, metrics: dict) -> None:
    """Every check of the entry passes on these metrics (measured by the caller)."""
    problems = verify.failures(name, metrics)
    assert not problems, "\n".join(problems)


def checked(name: str) -> dict:
    """Run the entry (its scene and `--set`s) and check every figure; its metrics."""
    res = verify.measure(name)
    assert res.status == "ok", (name, res.message)
    assert_passes(name, res.metrics)
    return res.metrics
