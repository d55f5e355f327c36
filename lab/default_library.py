"""Regenerate the default skill library shipped in the package, from the sample skill demonstrations.

    .venv/bin/python -m lab.default_library          (what `make library` runs)

trains FLW, FRW, AVOID, CORRIDOR and SLALOM on sample_logs/skills/<SKILL>.csv with the default (measured)
hyper-parameters and seed 0, and writes brec_inspect/data/default.brec, which `brec-inspect segment LOG`
and `brec-inspect LOG` use when no `--skills` is given. The training files are recorded relative to the
repository root, so the library says the same thing on every machine.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from brec_inspect.errors import BrecError
from brec_inspect.models.base import TrainingProgress
from brec_inspect.models.library import SkillLibrary, TrainingParams, default_library_path

SKILLS: tuple[str, ...] = ("FLW", "FRW", "AVOID", "CORRIDOR", "SLALOM")
"""The paper's five skills (§IV), in the order of the library's columns."""

REPO_ROOT = Path(__file__).resolve().parents[1]


def sample_skill_paths(root: Path = REPO_ROOT) -> dict[str, Path]:
    """SKILL -> sample_logs/skills/SKILL.csv under `root`.

    Raises:
        BrecError: a sample demonstration is missing (run `make samples`).
    """
    paths = {skill: root / "sample_logs" / "skills" / f"{skill}.csv" for skill in SKILLS}
    missing = [str(p) for p in paths.values() if not p.exists()]
    if missing:
        raise BrecError(f"sample skill demonstrations missing: {', '.join(missing)} (run `make samples`)")
    return paths


def build(
    root: Path = REPO_ROOT, params: TrainingParams | None = None, progress: TrainingProgress | None = None
) -> SkillLibrary:
    """Train the default library on the sample skill demonstrations under `root`."""
    from brec_inspect.importers import load_log
    from brec_inspect.training import train_skill_library

    demos = {skill: [load_log(path)] for skill, path in sample_skill_paths(root).items()}
    library = train_skill_library(demos, params or TrainingParams(), progress=progress)
    library.training_files = tuple(
        (skill, Path(file).resolve().relative_to(root.resolve()).as_posix(), digest)
        for skill, file, digest in library.training_files
    )
    return library


def main(argv: list[str] | None = None) -> int:
    from brec_inspect.cli.progress import training_bars

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", type=Path, default=default_library_path(), help="library to write")
    parser.add_argument("--root", type=Path, default=REPO_ROOT, help="folder holding sample_logs/")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    try:
        with training_bars(not args.quiet) as progress:
            library = build(args.root, progress=progress)
        library.save(args.output)
    except BrecError as err:
        print(f"default_library: error: {err}", file=sys.stderr)
        return 2
    print(f"wrote {args.output}: skills {', '.join(library.skills)} in {time.perf_counter() - start:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
