"""`baxter-guard --version`: the versions of this package and of the libraries it runs on."""

from __future__ import annotations

import importlib.metadata

import typer

from baxter_guard.cli.app import app, console


def library_versions() -> dict[str, str]:
    """baxter_guard, the C++ libraries compiled into the core, and Pinocchio."""
    from baxter_guard import _core  # imports the compiled module: a broken build fails here

    versions = {"baxter-guard": importlib.metadata.version("baxter-guard")}
    versions.update(
        {
            name.upper() if name in ("pcl", "kdl") else name.capitalize(): v
            for name, v in sorted(_core.library_versions().items())
        }
    )
    import pinocchio

    versions["Pinocchio"] = pinocchio.__version__
    return versions


def _print_version(value: bool) -> None:
    if value:
        for name, v in library_versions().items():
            console.print(f"{name} {v}", highlight=False)
        raise typer.Exit()


@app.callback()
def root(
    version: bool = typer.Option(
        False,
        "--version",
        callback=_print_version,
        is_eager=True,
        help="Print the versions of baxter-guard, PCL, Eigen, KDL and Pinocchio, then exit.",
    ),
) -> None:
    """Robot self-identification in a depth point cloud and collision prediction for a dual-arm Baxter."""
