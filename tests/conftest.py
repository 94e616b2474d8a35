import pytest


@pytest.fixture(scope="session")
def tiny_run(tmp_path_factory):
    """One full run of the tiny scenario through the CLI: (out dir, exit status)."""
    from silo.cli import main

    out = tmp_path_factory.mktemp("tiny")
    status = main(["run", "tiny", "--out", str(out), "--quiet"])
    return out, status
