"""The run-time guard refuses untested versions of the libraries used in private ways."""

import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from headopt import _versions
from headopt._versions import SUPPORTED, UnsupportedDependencyError, check_supported

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def fresh_guard(monkeypatch):
    monkeypatch.setattr(_versions, "_checked", set())


def test_installed_versions_are_supported(fresh_guard):
    for package in SUPPORTED:
        assert check_supported(package)


@pytest.mark.parametrize("found", ["8.0.0", "7.5.0", "7.3.1", "6.11.1"])
def test_untested_pymunk_is_refused_naming_package_version_and_range(fresh_guard,
                                                                      monkeypatch, found):
    monkeypatch.setattr(_versions, "_installed_version", lambda package: found)
    lo, hi = SUPPORTED["pymunk"]
    with pytest.raises(UnsupportedDependencyError) as info:
        check_supported("pymunk")
    message = str(info.value)
    assert f"pymunk {found} is installed" in message
    assert f"pymunk >={lo},<{hi}" in message


@pytest.mark.parametrize(("version", "ok"), [("7.4", True), ("7.4.0", True), ("7.4.9", True),
                                             ("7.5.0", False), ("7.3.1", False), ("8", False),
                                             ("8.0.0rc1", False), ("6.11.1", False)])
def test_range_is_half_open(version, ok):
    if ok:
        assert check_supported("pymunk", version) == version
    else:
        with pytest.raises(UnsupportedDependencyError):
            check_supported("pymunk", version)


def test_unknown_package_is_a_clear_error():
    with pytest.raises(KeyError, match="guarded: llvmlite, numba, pymunk"):
        check_supported("pymonk")


def test_importing_the_simulator_with_pymunk_8_fails_loudly():
    # a fresh interpreter whose metadata reports pymunk 8: the import of headopt.sim refuses
    code = ("import importlib.metadata as m\n"
            "real = m.version\n"
            "m.version = lambda name: '8.0.0' if name == 'pymunk' else real(name)\n"
            "from headopt.sim import simulate\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode != 0
    assert "UnsupportedDependencyError: pymunk 8.0.0 is installed" in done.stderr


def test_pyproject_bounds_are_the_guarded_ranges():
    deps = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]
    by_name = {d.split(">")[0].split("<")[0].split("[")[0].strip().lower(): d for d in deps}
    for package, (lo, hi) in SUPPORTED.items():
        spec = by_name[package].replace(" ", "")
        assert f">={lo}" in spec and f"<{hi}" in spec, (package, spec)


def test_every_dependency_is_bounded_both_ways():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    for dep in project["dependencies"] + project["optional-dependencies"]["test"]:
        spec = dep.split(";")[0]
        assert ">=" in spec and "<" in spec.replace("<=", ""), f"unbounded: {dep}"


def _bounds():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    out = {}
    for dep in project["dependencies"] + project["optional-dependencies"]["test"]:
        name = dep.split(">")[0].split("<")[0].split("[")[0].strip().lower()
        spec = dep.split(";")[0][len(dep.split(">")[0]):].replace(" ", "")
        lo = spec.split(">=")[1].split(",")[0]
        hi = spec.split(",<")[1]
        out[name] = (lo, hi)
    return out


def _pins(path):
    pins = {}
    for line in (ROOT / path).read_text().splitlines():
        if "==" in line and not line.startswith("#"):
            name, _, version = line.partition("==")
            pins[name.strip().lower().replace("_", "-")] = version.strip()
    return pins


@pytest.mark.parametrize("path", ["requirements/low.txt",
                                  "requirements/lock-linux-x86_64-py3.11.txt"])
def test_pinned_sets_lie_within_the_bounds(path):
    pins = _pins(path)
    for name, (lo, hi) in _bounds().items():
        version = pins[name.replace("_", "-")]
        v = _versions.parse_version(version)
        assert _versions.parse_version(lo) <= v < _versions.parse_version(hi), (name, version)


def test_low_set_pins_each_dependency_at_its_lower_bound():
    pins = _pins("requirements/low.txt")
    for name, (lo, _) in _bounds().items():
        version = _versions.parse_version(pins[name.replace("_", "-")])
        lower = _versions.parse_version(lo)
        # the lowest release of the bound's series: 2.0 -> 2.0.x, 1.17 -> 1.17.x, 3.6.7 exact
        assert version[:len(lower)] == lower, (name, pins[name], lo)
