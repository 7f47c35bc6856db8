"""Shared fixtures: the repository, the capsule, and the CLI's skeleton of it."""

import json
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
CAPSULE = ROOT / "data" / "shapes" / "capsule.off"


def cli_binary() -> pathlib.Path:
    """The CLI built from this checkout: $RBFSKEL_BIN, or target/release/rbfskel
    (built with cargo when missing; CI's cargo test has built it)."""
    if os.environ.get("RBFSKEL_BIN"):
        return pathlib.Path(os.environ["RBFSKEL_BIN"])
    exe = ROOT / "target" / "release" / "rbfskel"
    if not exe.exists():
        subprocess.run(["cargo", "build", "--release", "--quiet", "--bin", "rbfskel"], cwd=ROOT, check=True)
    return exe


def run_cli(*args) -> subprocess.CompletedProcess:
    return subprocess.run([str(cli_binary()), *map(str, args)], cwd=ROOT, check=True, capture_output=True, text=True)


@pytest.fixture(scope="session")
def capsule() -> pathlib.Path:
    return CAPSULE


@pytest.fixture(scope="session")
def cli_capsule(tmp_path_factory) -> tuple[pathlib.Path, dict]:
    """The CLI's skeleton of the capsule with --solver pou: the file and its JSON."""
    out = tmp_path_factory.mktemp("cli") / "capsule.json"
    run_cli("skeleton", CAPSULE, "-o", out, "--solver", "pou", "--quiet")
    return out, json.loads(out.read_text())


@pytest.fixture(scope="session")
def py_capsule():
    import rbfskel

    return rbfskel.skeletonize(str(CAPSULE), solver="pou")
