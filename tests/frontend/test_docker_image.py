"""The Docker demo image, read without a Docker daemon: dependencies pinned by
``.ci/constraints.txt`` and installed before the source is copied, an unprivileged user, a
health check on ``/healthz``, and every file it copies present in the checkout.
(``hadolint Dockerfile`` is the lint; this test needs neither it nor Docker.)"""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

ROOT = Path(__file__).resolve().parents[2]


def _instructions() -> list[tuple[str, str]]:
    text = (ROOT / "Dockerfile").read_text().replace("\\\n", " ")
    lines = [line.strip() for line in text.splitlines()]
    return [
        (line.split(None, 1)[0].upper(), line.split(None, 1)[1])
        for line in lines
        if line and not line.startswith("#")
    ]


def _pins() -> dict[str, str]:
    pins = {}
    for line in (ROOT / ".ci/constraints.txt").read_text().splitlines():
        if line and not line.startswith("#"):
            name, version = line.split("==")
            pins[canonicalize_name(name)] = version
    return pins


def test_every_runtime_dependency_is_pinned_within_its_range():
    pins = _pins()
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    for spec in project["dependencies"]:
        requirement = Requirement(spec)
        name = canonicalize_name(requirement.name)
        assert name in pins, f"{name} is not pinned in .ci/constraints.txt"
        assert requirement.specifier.contains(pins[name]), (name, pins[name], spec)


def test_dependencies_install_before_the_source_and_the_image_runs_unprivileged():
    steps = _instructions()
    copies = [(k, args) for k, (op, args) in enumerate(steps) if op == "COPY"]
    pinned = next(k for k, args in copies if ".ci/constraints.txt" in args)
    install = next(
        k for k, (op, args) in enumerate(steps) if op == "RUN" and "-c constraints.txt" in args
    )
    first_source = next(k for k, args in copies if args.split()[0] in ("core", "app", "frontend"))
    assert pinned < install < first_source
    for _, args in copies:
        for source in args.split()[:-1]:
            assert (ROOT / source).exists(), f"COPY {source}: not in the checkout"
    user = [args for op, args in steps if op == "USER"]
    assert user and re.fullmatch(r"[1-9]\d*(:\d+)?", user[-1]), user
    health = " ".join(args for op, args in steps if op == "HEALTHCHECK")
    assert "/healthz" in health
    assert any(op == "VOLUME" and "/data" in args for op, args in steps)
