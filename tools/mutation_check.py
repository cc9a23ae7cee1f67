"""Mutation check of the C++ perception core: each mutant flips one operator or constant in a stage
(cpp/baxter_guard/perception/), the core is rebuilt and the tests that exercise it are run against
the mutant; a mutant that no test fails on survived, and points at a test gap (or is equivalent).

    python tools/mutation_check.py -o build/mutation.md            # baseline, then every mutant
    python tools/mutation_check.py --list                          # the mutants, by name
    python tools/mutation_check.py --only "eq9 d_TH halved" -o m.md

Never touches the main tree's sources or builds: the committed tree (--ref, default HEAD) is written
into a scratch copy (--scratch, default /tmp/baxter_guard_mutation/src; only changed files are
rewritten, so rebuilds stay incremental) and built in its own directory (<scratch>/build) with
cmake -G Ninja and the venv's pybind11, like build/dev. --overlay copies files of the working tree
over the copy (new tests not committed yet). Per mutant: the snippet is replaced (it must occur
exactly once in its file), the module `_core` and the gtests are rebuilt, ctest runs the gtests of
the core and pytest the perception tests, with the editable install's import hook removed and the
mutant module first on the path (checked before each run); then the source is restored. A mutant
that does not build is reported as such; one whose tests exceed --timeout counts as killed.

The markdown table (mutant, file:line, result, killing tests, times) is rewritten atomically to
-o after every mutant. Exit status: 0 when every mutant was killed, 1 when some survived, 2 on a
usage or setup error (snippet not found, baseline failing)."""

from __future__ import annotations

import argparse
import io
import json
import os
import platform
import shutil
import signal
import subprocess
import sys
import sysconfig
import tarfile
import tempfile
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
DEFAULT_SCRATCH = Path("/tmp/baxter_guard_mutation")
# The perception tests: pytest files that run the core's stages (those missing from the copy are
# skipped, with a warning: modules move between packages).
DEFAULT_PYTESTS = (
    "tests/test_core_vs_reference.py",
    "tests/test_pipeline_analytic.py",
    "tests/test_reference.py",
    "tests/test_guard.py",
    "tests/test_failure_causes.py",
    "tests/test_core_mutants.py",
)
# gtest executables of the frame sources: they link baxter_guard_io, not the core, so no mutant of
# the core reaches them (and the threaded ones are slow); ctest leaves them out.
IO_TEST_EXECUTABLES = {
    "test_latest_frame",
    "test_supervised_source",
    "test_openni2_source",
    "test_freenect_source",
    "test_kinect_raw",
    "test_freenect_fakenect",
}


class SetupError(Exception):
    """The check cannot run: a snippet not found, a failing baseline, a build that does not configure."""


@dataclass(frozen=True)
class Mutant:
    name: str
    file: str  # relative to the repository root
    find: str  # occurs exactly once in the file
    replace: str


P = "cpp/baxter_guard/perception/"
MUTANTS = (
    # Stage 2, eq. 1: the cloud.
    Mutant(
        "eq1 u - cx to u + cx",
        P + "cloud.cpp",
        "(static_cast<float>(u) - cx) * inv_fx",
        "(static_cast<float>(u) + cx) * inv_fx",
    ),
    Mutant("depth range max exclusive", P + "cloud.cpp", "raw > max_raw) continue;", "raw >= max_raw) continue;"),
    # Stage 3, eq. 6-7: the ROI.
    Mutant(
        "ROI radius +10%",
        P + "roi.cpp",
        "radius_ = static_cast<float>(roi_radius_m);",
        "radius_ = static_cast<float>(1.1 * roi_radius_m);",
    ),
    Mutant(
        "eq7 < to <=", P + "roi.cpp", "if (!(best2 < radius2)) return false;", "if (!(best2 <= radius2)) return false;"
    ),
    Mutant(
        "nearest x_k rounds down",
        P + "roi.cpp",
        "static_cast<int>(std::lround(t * m))",
        "static_cast<int>(std::floor(t * m))",
    ),
    Mutant(
        "ROI grid reach without half a step",
        P + "roi.cpp",
        "const double reach = roi_radius_m + 0.5 * max_step;",
        "const double reach = roi_radius_m + 0.0 * max_step;",
    ),
    Mutant(
        "ROI early exit && to ||",
        P + "roi.cpp",
        "if (lb2 >= best2 && lb2 >= best_point2) break;",
        "if (lb2 >= best2 || lb2 >= best_point2) break;",
    ),
    Mutant(
        "segment distance unclamped",
        P + "segment_distance.hpp",
        "const float c = std::clamp(t, 0.0f, 1.0f);",
        "const float c = t;",
    ),
    # Stage 4, eq. 8: continuous k-means.
    Mutant(
        "k-means iteration count -1",
        P + "kmeans.cpp",
        "for (int it = 0; it < iterations; ++it) {",
        "for (int it = 1; it < iterations; ++it) {",
    ),
    Mutant(
        "k-means seed 0 nearest the sum, not the centroid",
        P + "kmeans.cpp",
        "for (double& v : c) v /= static_cast<double>(n);",
        "for (double& v : c) v /= 1.0;",
    ),
    Mutant(
        "empty cluster takes from a singleton",
        P + "kmeans.cpp",
        "if (sizes_[labels[i]] >= 2 && distance2_[i] > farthest2)",
        "if (sizes_[labels[i]] >= 1 && distance2_[i] > farthest2)",
    ),
    # Stages 5, 7, 8: eq. 9, 11, 12 and the previous method.
    Mutant(
        "eq9 d_TH halved",
        P + "classify.cpp",
        "if (min_distance[j] < robot_threshold_m) {",
        "if (min_distance[j] < 0.5 * robot_threshold_m) {",
    ),
    Mutant(
        "eq11 < to <=",
        P + "classify.cpp",
        "(mean - end_effectors.col(0)).norm() < object_radius_m ||",
        "(mean - end_effectors.col(0)).norm() <= object_radius_m ||",
    ),
    Mutant(
        "eq11 right end-effector ignored",
        P + "classify.cpp",
        "(mean - end_effectors.col(1)).norm() < object_radius_m)",
        "(mean - end_effectors.col(0)).norm() < object_radius_m)",
    ),
    Mutant(
        "eq12 d_obs +10%",
        P + "classify.cpp",
        "          obstacle_radius_m)\n        superpixel_arms[j]",
        "          1.1 * obstacle_radius_m)\n        superpixel_arms[j]",
    ),
    Mutant(
        "previous method R doubled",
        P + "classify.cpp",
        "out.robot[i] = points.distance[i] < previous_radius_m;",
        "out.robot[i] = points.distance[i] < 2.0 * previous_radius_m;",
    ),
    # Stage 6, eq. 10: the sphere model.
    Mutant(
        "eq10 k_fr to 1-k_fr",
        P + "sphere_model.cpp",
        "radii_[s] = k_fr * radii_[s] + (1.0 - k_fr) * raw_radii_[s];",
        "radii_[s] = (1.0 - k_fr) * radii_[s] + k_fr * raw_radii_[s];",
    ),
    Mutant(
        "T_k < to <=",
        P + "sphere_model.cpp",
        "if (distances_.size(s) < min_points_) continue;",
        "if (distances_.size(s) <= min_points_) continue;",
    ),
    Mutant(
        "radius quantile rank ceil to floor",
        P + "quantile.hpp",
        "std::ceil(q * static_cast<double>(n))",
        "std::floor(q * static_cast<double>(n))",
    ),
    Mutant(
        "envelope filtered from r_k, not R_k",
        P + "sphere_model.cpp",
        "(1.0 - k_fr) * raw_envelopes_[s];",
        "(1.0 - k_fr) * raw_radii_[s];",
    ),
    Mutant(
        "occlusion prior off for r*",
        P + "sphere_model.cpp",
        "radii_out_[s] = std::max(radii_[s], segment_radius_[g]);",
        "radii_out_[s] = radii_[s];",
    ),
    Mutant(
        "envelope learns while still",
        P + "sphere_model.cpp",
        "norm() < envelope_motion_m_;",
        "norm() < 0.0;",
    ),
    # Stage 9, eq. 13: the collision pair.
    Mutant(
        "eq13 k_fo to 1-k_fo",
        P + "collision.cpp",
        "Eigen::Vector3d(k_fo_ * p_ + (1.0 - k_fo_) * p_co)",
        "Eigen::Vector3d((1.0 - k_fo_) * p_ + k_fo_ * p_co)",
    ),
    Mutant(
        "distance sign: + r*_k",
        P + "collision.hpp",
        "return (p - centres_.col(k)).norm() - r_k;",
        "return (p - centres_.col(k)).norm() + r_k;",
    ),
    Mutant(
        "conservative takes the farther pair",
        P + "collision.cpp",
        "if (conservative && out.distance_raw < out.distance) {",
        "if (conservative && out.distance_raw > out.distance) {",
    ),
    # The guard method's rules (surface_rules.cpp).
    Mutant(
        "noise sigma_z (z-0.4)^2 to (z-0.4)",
        P + "surface_rules.cpp",
        "b_per_m * (z_m - 0.4) * (z_m - 0.4);",
        "b_per_m * (z_m - 0.4);",
    ),
    Mutant(
        "release without the noise margin",
        P + "surface_rules.cpp",
        "if (outside > margin && !(rules.union_of_spheres",
        "if (outside > 0.0f && !(rules.union_of_spheres",
    ),
    Mutant(
        "surface obstacle min_points >= to >",
        P + "surface_rules.cpp",
        "if (near[arm][j] >= min_points)",
        "if (near[arm][j] > min_points)",
    ),
    Mutant(
        "surface obstacle reach without r*_k",
        P + "surface_rules.cpp",
        "d_obs + static_cast<float>(spheres.radius(s,",
        "d_obs + 0.0f * static_cast<float>(spheres.radius(s,",
    ),
)


@dataclass
class Outcome:
    mutant: Mutant
    line: int
    result: str  # killed, survived, build failed, killed (timeout)
    killers: list[str] = field(default_factory=list)
    build_s: float = 0.0
    test_s: float = 0.0


def log(message: str) -> None:
    print(f"[{time.strftime('%H:%M:%S')}] {message}", flush=True)


def run(cmd: list[str], *, cwd: Path | None = None, env: dict | None = None, timeout: float | None = None):
    """The command's CompletedProcess (stdout and stderr together); TimeoutExpired propagates."""
    return subprocess.run(
        cmd, cwd=cwd, env=env, timeout=timeout, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
    )


def write_atomic(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    with os.fdopen(fd, "w") as f:
        f.write(text)
    os.replace(tmp, path)


# --- the scratch copy ---------------------------------------------------------------------------


def sync_tree(ref: str, src: Path) -> int:
    """Write the tree of `ref` into `src`, rewriting only files whose content differs (so that their
    mtimes, and the build, stay as they were); files of an earlier sync that `ref` lacks are removed.
    Returns the number of files written."""
    archive = subprocess.run(["git", "-C", str(REPO), "archive", "--format=tar", ref], stdout=subprocess.PIPE)
    if archive.returncode != 0:
        raise SetupError(f"git archive {ref!r} failed (exit {archive.returncode})")
    manifest = src / ".mutation_manifest.json"
    previous = set(json.loads(manifest.read_text())) if manifest.exists() else set()
    written, names = 0, []
    with tarfile.open(fileobj=io.BytesIO(archive.stdout)) as tar:
        for member in tar.getmembers():
            if not member.isfile():
                continue
            names.append(member.name)
            data = tar.extractfile(member).read()
            target = src / member.name
            if target.exists() and target.read_bytes() == data:
                continue
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_bytes(data)
            target.chmod(member.mode & 0o777)
            written += 1
    for gone in previous - set(names):
        (src / gone).unlink(missing_ok=True)
    write_atomic(manifest, json.dumps(sorted(names)))
    return written


def overlay(entries: list[str], src: Path) -> None:
    """Each entry PATH copies the working tree's PATH into the copy; PATH=FILE copies FILE there."""
    for entry in entries:
        rel, _, given = entry.partition("=")
        source = Path(given) if given else REPO / rel
        if not source.is_file():
            raise SetupError(f"--overlay {entry}: no such file {source}")
        target = src / rel
        if not (target.exists() and target.read_bytes() == source.read_bytes()):
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(source, target)  # a new mtime: ninja rebuilds what depends on it
    # In the manifest, so that the next sync removes (or restores) what was overlaid.
    manifest = src / ".mutation_manifest.json"
    names = set(json.loads(manifest.read_text())) | {entry.partition("=")[0] for entry in entries}
    write_atomic(manifest, json.dumps(sorted(names)))


def locate(mutant: Mutant, src: Path) -> tuple[str, int]:
    """The pristine text of the mutant's file and the line of its snippet; SetupError unless the
    snippet occurs exactly once."""
    path = src / mutant.file
    if not path.is_file():
        raise SetupError(f"mutant {mutant.name!r}: file {mutant.file} not found in {src}")
    text = path.read_text()
    count = text.count(mutant.find)
    if count != 1:
        raise SetupError(f"mutant {mutant.name!r}: snippet {mutant.find!r} occurs {count} times in {mutant.file}")
    return text, text[: text.index(mutant.find)].count("\n") + 1


# --- build ----------------------------------------------------------------------------------------


def venv_tool(name: str) -> str:
    path = Path(sys.executable).parent / name
    if not path.exists():
        raise SetupError(f"{path} not found: run this script with the project's venv Python (.venv/bin/python)")
    return str(path)


def configure(src: Path, build: Path) -> None:
    if (build / "build.ninja").exists():
        return
    import pybind11

    purelib = sysconfig.get_paths()["purelib"]
    cmd = [
        venv_tool("cmake"),
        "-S",
        str(src),
        "-B",
        str(build),
        "-G",
        "Ninja",
        f"-DCMAKE_MAKE_PROGRAM={venv_tool('ninja')}",
        "-DCMAKE_BUILD_TYPE=Release",  # as build/dev
        "-DBAXTER_GUARD_BUILD_TESTS=ON",
        "-DSKBUILD=2",  # adds cpp/bindings, the module _core
        f"-DPython_EXECUTABLE={sys.executable}",
        f"-Dpybind11_DIR={pybind11.get_cmake_dir()}",
        f"-DCMAKE_PREFIX_PATH={purelib}",
    ]
    log("configuring " + str(build))
    result = run(cmd)
    if result.returncode != 0:
        raise SetupError(f"cmake configure failed:\n{result.stdout[-4000:]}")


def build_all(build: Path, jobs: int, timeout: float) -> tuple[bool, str]:
    try:
        result = run([venv_tool("ninja"), "-C", str(build), f"-j{jobs}"], timeout=timeout)
    except subprocess.TimeoutExpired:
        return False, f"build exceeded {timeout:.0f} s"
    return result.returncode == 0, result.stdout[-3000:]


def core_module(build: Path) -> Path:
    found = sorted((build / "cpp" / "bindings").glob("_core*.so"))
    if len(found) != 1:
        raise SetupError(f"expected one _core*.so in {build / 'cpp' / 'bindings'}, found {found}")
    return found[0]


# --- the Python side: the copied package with the freshly built module ---------------------------

SITECUSTOMIZE = '''"""Written by tools/mutation_check.py: the editable install's import hook would load the main
tree's package and module; without it, this folder (first on PYTHONPATH) is where baxter_guard is."""
import sys

sys.meta_path[:] = [f for f in sys.meta_path if "editable" not in type(f).__module__]
'''

PROBE = '''"""Written by tools/mutation_check.py, loaded by pytest -p: fails the session unless baxter_guard
and its module _core come from this folder."""
import os

import pytest


def pytest_sessionstart(session):
    import baxter_guard
    import baxter_guard._core as core

    expected = os.environ["BAXTER_GUARD_MUTATION_PKG"]
    for module in (baxter_guard, core):
        if not os.path.realpath(module.__file__).startswith(os.path.realpath(expected) + os.sep):
            raise pytest.UsageError(f"{module.__name__} imported from {module.__file__}, not from {expected}")
'''


def stage_package(src: Path, pkg: Path) -> None:
    """pkg/baxter_guard: a copy of the scratch python/baxter_guard and urdf/ (no module yet)."""
    target = pkg / "baxter_guard"
    if target.exists():
        shutil.rmtree(target)
    shutil.copytree(src / "python" / "baxter_guard", target, ignore=shutil.ignore_patterns("__pycache__", "*.so"))
    shutil.copytree(src / "urdf", target / "urdf")
    (pkg / "sitecustomize.py").write_text(SITECUSTOMIZE)
    (pkg / "mutation_probe.py").write_text(PROBE)


def python_env(pkg: Path) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(pkg)
    env["BAXTER_GUARD_MUTATION_PKG"] = str(pkg)
    env["PYTHONDONTWRITEBYTECODE"] = "1"
    return env


def install_module(build: Path, pkg: Path) -> Path:
    built = core_module(build)
    for old in (pkg / "baxter_guard").glob("_core*.so"):
        old.unlink()
    target = pkg / "baxter_guard" / built.name
    shutil.copy2(built, target)
    return target


def check_import(pkg: Path, src: Path) -> str:
    """Where the test process imports the module from; SetupError unless from pkg."""
    code = "import baxter_guard._core as c; print(c.__file__)"
    result = run([sys.executable, "-c", code], cwd=src, env=python_env(pkg))
    where = result.stdout.strip().splitlines()[-1] if result.stdout.strip() else ""
    if result.returncode != 0 or not where.startswith(str(pkg) + os.sep):
        raise SetupError(f"the tests would import baxter_guard._core from {where or result.stdout!r}, not from {pkg}")
    return where


# --- tests ----------------------------------------------------------------------------------------


def core_gtests(build: Path) -> list[str]:
    """The ctest tests whose executable is a gtest of the core (not a frame source's)."""
    result = run([venv_tool("ctest"), "--test-dir", str(build), "--show-only=json-v1"])
    if result.returncode != 0:
        raise SetupError(f"ctest --show-only failed:\n{result.stdout[-2000:]}")
    names = []
    for test in json.loads(result.stdout)["tests"]:
        command = test.get("command") or [""]
        if Path(command[0]).name not in IO_TEST_EXECUTABLES:
            names.append(test["name"])
    if not names:
        raise SetupError(f"ctest in {build} lists no gtest of the core")
    return names


def junit_failures(path: Path) -> list[str]:
    if not path.exists():
        return []
    failed = []
    for case in ET.parse(path).iter("testcase"):
        if case.find("failure") is not None or case.find("error") is not None:
            where, name = case.get("classname", ""), case.get("name", "?")
            failed.append(f"{where}::{name}" if where and where != name else name)
    return failed


def run_ctest(build: Path, names: list[str], work: Path, timeout: float) -> list[str]:
    """The failing gtests (["ctest timeout"] when the run exceeds `timeout`)."""
    listing, report = work / "ctest_tests.txt", work / "ctest.xml"
    listing.write_text("\n".join(names) + "\n")
    report.unlink(missing_ok=True)
    cmd = [venv_tool("ctest"), "--test-dir", str(build), "--tests-from-file", str(listing)]
    cmd += ["--timeout", str(int(timeout)), "--output-junit", str(report)]
    try:
        result = run(cmd, timeout=timeout + 30)
    except subprocess.TimeoutExpired:
        return ["ctest timeout"]
    failed = [f"gtest {name}" for name in junit_failures(report)]
    if result.returncode != 0 and not failed:
        failed = [f"ctest exit {result.returncode}"]
    return failed


def run_pytest(pkg: Path, src: Path, files: list[str], work: Path, timeout: float) -> list[str]:
    report = work / "pytest.xml"
    report.unlink(missing_ok=True)
    cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p", "mutation_probe"]
    cmd += ["-o", "junit_family=xunit1", f"--junitxml={report}", *files]
    try:
        result = run(cmd, cwd=src, env=python_env(pkg), timeout=timeout)
    except subprocess.TimeoutExpired:
        return ["pytest timeout"]
    if result.returncode in (2, 3, 4):  # interrupted, internal error, usage error: not a test failing
        raise SetupError(f"pytest could not run (exit {result.returncode}):\n{result.stdout[-3000:]}")
    failed = []
    for name in junit_failures(report):
        module, _, test = name.rpartition("::")
        failed.append(f"{module.replace('.', '/')}.py::{test}" if module else test)
    if result.returncode != 0 and not failed:
        failed = [f"pytest exit {result.returncode}"]
    return failed


# --- the report -----------------------------------------------------------------------------------


def table(outcomes: list[Outcome], header: str) -> str:
    def killers(o: Outcome) -> str:
        if not o.killers:
            return "-"
        shown = ", ".join(f"`{k}`" for k in o.killers[:3])
        return shown + (f" (+{len(o.killers) - 3} more)" if len(o.killers) > 3 else "")

    lines = [
        header,
        "",
        "| mutant | file:line | result | killing tests | build s | tests s |",
        "|---|---|---|---|---|---|",
    ]
    for o in outcomes:
        name = o.mutant.name.replace("|", "\\|")  # a table cell
        where = f"`{o.mutant.file.removeprefix('cpp/baxter_guard/')}:{o.line}`"
        lines.append(f"| {name} | {where} | {o.result} | {killers(o)} | {o.build_s:.0f} | {o.test_s:.0f} |")
    killed = sum(o.result.startswith("killed") for o in outcomes)
    survived = [o.mutant.name for o in outcomes if o.result == "survived"]
    lines += ["", f"{killed} of {len(outcomes)} killed; survived: {', '.join(survived) or 'none'}.", ""]
    lines += ["Every killing test:", ""]
    lines += [f"- {o.mutant.name}: {', '.join(o.killers) or '-'}" for o in outcomes]
    return "\n".join(lines) + "\n"


def machine() -> str:
    try:
        os_name = dict(line.split("=", 1) for line in Path("/etc/os-release").read_text().splitlines() if "=" in line)[
            "PRETTY_NAME"
        ].strip('"')
    except (OSError, KeyError):
        os_name = platform.platform()
    return f"{os.cpu_count()} cores, {os_name}, load {os.getloadavg()[0]:.1f} at the start"


# --- main -----------------------------------------------------------------------------------------


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0], formatter_class=argparse.RawTextHelpFormatter
    )
    parser.add_argument("-o", "--output", type=Path, help="markdown table written here (atomically)")
    parser.add_argument("--list", action="store_true", help="list the mutants and exit")
    parser.add_argument("--only", action="append", default=[], metavar="NAME", help="run this mutant (repeatable)")
    parser.add_argument("--ref", default="HEAD", help="the commit to mutate (default HEAD)")
    parser.add_argument("--scratch", type=Path, default=DEFAULT_SCRATCH, help=f"default {DEFAULT_SCRATCH}")
    parser.add_argument(
        "--overlay", nargs="+", default=[], metavar="PATH[=FILE]", help="working-tree files (or FILE) copied over"
    )
    parser.add_argument("--pytest", nargs="+", metavar="FILE", help="pytest files (default: the perception tests)")
    parser.add_argument("--jobs", type=int, default=2, help="ninja -j (default 2)")
    parser.add_argument("--timeout", type=float, default=600, help="seconds for ctest and for pytest, each (600)")
    parser.add_argument("--build-timeout", type=float, default=3600, help="seconds for one build (3600)")
    parser.add_argument("--no-baseline", action="store_true", help="skip the unmutated run")
    return parser.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    signal.signal(signal.SIGTERM, lambda signum, frame: sys.exit(128 + signum))  # so that `finally` restores
    by_name = {m.name.lower(): m for m in MUTANTS}
    if args.list:
        for m in MUTANTS:
            print(f"{m.name:50s} {m.file}")
        return 0
    unknown = [n for n in args.only if n.lower() not in by_name]
    if unknown:
        print(f"unknown mutant(s) {unknown}; --list shows the {len(MUTANTS)} names", file=sys.stderr)
        return 2
    selected = [by_name[n.lower()] for n in args.only] if args.only else list(MUTANTS)
    src, build, pkg, work = (args.scratch / d for d in ("src", "build", "pkg", "work"))
    for d in (src, build, pkg, work):
        d.mkdir(parents=True, exist_ok=True)
    resolved = run(["git", "-C", str(REPO), "rev-parse", "--verify", "--quiet", args.ref + "^{commit}"])
    if resolved.returncode != 0:
        print(f"mutation_check: --ref {args.ref!r} is not a commit of {REPO}", file=sys.stderr)
        return 2
    commit = resolved.stdout.strip()  # once: HEAD may move while this runs
    header = f"Mutation check of {args.ref} ({commit[:7]}), {time.strftime('%Y-%m-%d')}, {machine()}."
    if args.overlay:
        header += f" Overlaid: {', '.join(e.partition('=')[0] for e in args.overlay)}."
    try:
        log(f"syncing {args.ref} ({commit[:7]}) into {src}: {sync_tree(commit, src)} files written")
        overlay(args.overlay, src)
        located = {m.name: locate(m, src) for m in selected}  # every snippet found once, before any build
        files = args.pytest or [f for f in DEFAULT_PYTESTS if (src / f).exists()]
        for f in set(args.pytest or DEFAULT_PYTESTS) - set(files):
            log(f"warning: {f} is not in the copy, not run")
        stage_package(src, pkg)
        configure(src, build)
        started = time.monotonic()
        log("building (the first build takes minutes)")
        ok, output = build_all(build, args.jobs, args.build_timeout)
        if not ok:
            raise SetupError(f"the unmutated tree does not build:\n{output}")
        log(f"built in {time.monotonic() - started:.0f} s")
        install_module(build, pkg)
        log(f"the tests import {check_import(pkg, src)}")
        gtests = core_gtests(build)
        log(f"{len(gtests)} gtests of the core; pytest: {' '.join(files)}")
        if not args.no_baseline:
            started = time.monotonic()
            failed = run_ctest(build, gtests, work, args.timeout) + run_pytest(pkg, src, files, work, args.timeout)
            if failed:
                raise SetupError(f"the unmutated build fails {failed}: fix that first")
            log(f"baseline passes in {time.monotonic() - started:.0f} s")
    except SetupError as e:
        print(f"mutation_check: {e}", file=sys.stderr)
        return 2

    outcomes: list[Outcome] = []
    for i, mutant in enumerate(selected, 1):
        text, line = located[mutant.name]
        path = src / mutant.file
        outcome = Outcome(mutant, line, "survived")
        log(f"[{i}/{len(selected)}] {mutant.name} ({mutant.file}:{line})")
        try:
            path.write_text(text.replace(mutant.find, mutant.replace))
            started = time.monotonic()
            ok, output = build_all(build, args.jobs, args.build_timeout)
            outcome.build_s = time.monotonic() - started
            if not ok:
                errors = [line for line in output.splitlines() if "error:" in line] or output.splitlines()[-1:]
                outcome.result, outcome.killers = "build failed", [errors[0].strip()[:160]]
            else:
                install_module(build, pkg)
                check_import(pkg, src)
                started = time.monotonic()
                outcome.killers = run_ctest(build, gtests, work, args.timeout)
                outcome.killers += run_pytest(pkg, src, files, work, args.timeout)
                outcome.test_s = time.monotonic() - started
                if any(k.endswith("timeout") for k in outcome.killers):
                    outcome.result = "killed (timeout)"
                elif outcome.killers:
                    outcome.result = "killed"
        except SetupError as e:
            print(f"mutation_check: {mutant.name}: {e}", file=sys.stderr)
            return 2
        finally:
            path.write_text(text)
        log(
            f"    {outcome.result.upper()}: build {outcome.build_s:.0f} s, tests {outcome.test_s:.0f} s, "
            f"{outcome.killers[:3]}"
        )
        outcomes.append(outcome)
        if args.output:
            write_atomic(args.output, table(outcomes, header))
    log("rebuilding the restored tree")
    build_all(build, args.jobs, args.build_timeout)
    install_module(build, pkg)
    print(table(outcomes, header))
    return 1 if any(o.result == "survived" for o in outcomes) else 0


if __name__ == "__main__":
    sys.exit(main())
