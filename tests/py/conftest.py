"""Shared pytest setup."""

from __future__ import annotations

import os
from collections.abc import Iterator

import pytest
from hypothesis import HealthCheck, settings

# Fuzzing (tests/py/test_fuzz_*.py): a few examples per test in a plain run, more in CI's fuzzing block
# (scripts/test.sh: --hypothesis-profile ci); no example database written into the checkout. The
# per-example deadline is the tests' own (tests/fuzz/properties.py, bounded: an alarm that also stops a
# hang); Hypothesis' deadline is off, as it fails on timings of a loaded machine.
for _name, _examples in (("dev", 40), ("ci", 600)):
    settings.register_profile(_name, max_examples=_examples, deadline=None, database=None, print_blob=True,
                              suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                                     HealthCheck.function_scoped_fixture])
settings.load_profile("dev")


@pytest.fixture(autouse=True, scope="session")
def _sb3_log_folder(tmp_path_factory: pytest.TempPathFactory) -> Iterator[None]:
    """SB3 models trained without a logger create an empty $TMPDIR/SB3-<date> folder per learn(); keep
    them under pytest's temporary directory instead of the system's."""
    previous = os.environ.get("SB3_LOGDIR")
    os.environ["SB3_LOGDIR"] = str(tmp_path_factory.mktemp("sb3-logs"))
    yield
    if previous is None:
        os.environ.pop("SB3_LOGDIR", None)
    else:
        os.environ["SB3_LOGDIR"] = previous
