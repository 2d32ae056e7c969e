"""The code's contract limits that the docs quote (bounded work per step, tolerances, the
number of step warnings), from the table the Rust code exports (`cargo run --release -p xtask --
constants --json`, xtask/src/constants.rs, which names each constant by its path), and the
tuner's cost and timeout defaults, read from keso_asmc.tuner.study.

    python docs/tools/constants.py [--docs | --check]

`--check` fails when a page quotes another value or a phrase is gone (python/keso_asmc/docgen/blocks.py;
python/tests/test_docs_numbers.py runs it), `--docs` rewrites the values.
"""
import functools
import json
import pathlib
import subprocess
import sys

from keso_asmc import docgen
from keso_asmc.docgen import Phrase

ROOT = pathlib.Path(__file__).resolve().parents[2]
COMMAND = "python docs/tools/constants.py"


@functools.cache
def constants() -> dict:
    """{name: value} of xtask's `constants --json`."""
    r = subprocess.run(["cargo", "run", "--quiet", "--release", "-p", "xtask", "--", "constants", "--json"],
                       cwd=ROOT, capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"`cargo run -p xtask -- constants --json` failed:\n{r.stderr[-2000:]}")
    return json.loads(r.stdout)


def constant(name: str) -> float:
    return float(constants()[name])


# (page, template, constants): each {} is the constant's value (compared by value).
PHRASES = [
    ("bad-input.md", "(more than {} controller samples, more than {} plant RK4 substeps, or, with the plant's "
     "default adaptive integrator, h > {} s or more than {} steps;",
     ("MAX_SAMPLES_PER_STEP", "MAX_SUBSTEPS_PER_STEP", "MAX_ADAPTIVE_STEP", "MAX_STEPS")),
    ("developer/conformance.md", "KesoAsmc's {} samples) is a Discard", ("MAX_SAMPLES_PER_STEP",)),
    ("guide/diagnostics.md", "one step would run more than {} controller samples;", ("MAX_SAMPLES_PER_STEP",)),
    ("fmus/KesoAsmc.md", "holds t_k (within {}·Ts) runs it", ("SAMPLE_TOLERANCE",)),
    ("fmus/KesoAsmc.md", "then one per change of h (at most {}).", ("STEP_CHANGES_REPORTED",)),
    ("fmus/KesoAsmc.md", "with a relative tolerance of {}, never with `==`", ("TIME_TOLERANCE",)),
    ("guide/communication-step.md", "holds a t_k (within {} Ts) runs that sample", ("SAMPLE_TOLERANCE",)),
    ("guide/communication-step.md", "A step of at least Ts within {} Ts counts as h >= Ts; intervals within {} of Ts,",
     ("SAMPLE_TOLERANCE", "SAMPLE_TOLERANCE")),
    ("guide/communication-step.md", "at most {} such messages per instance in all,", ("STEP_CHANGES_REPORTED",)),
]


def tuner_defaults() -> list:
    """The tuner's cost and timeout defaults (python/keso_asmc/tuner/study.py's dataclasses) as tuning-tool.md
    quotes them."""
    from keso_asmc.tuner.study import Cost, Study

    c = Cost()
    timeout = Study.__dataclass_fields__["timeout"].default
    page = "guide/tuning-tool.md"
    return [
        Phrase(page, "[mm s; activity in V/s, weight default {}]", (c.activity_weight,)),
        Phrase(page, "+ penalty (default {}) per violated constraint", (c.penalty,)),
        Phrase(page, "`position_limits` (default [{}, {}] m,", tuple(c.position_limits)),
        Phrase(page, "`max_saturated_fraction` ({} %) of the samples", (100 * c.max_saturated_fraction,)),
        Phrase(page, "`max_pinned_fraction` ({} %) of the samples", (100 * c.max_pinned_fraction,)),
        Phrase(page, "after `timeout` seconds (default {}) its future", (timeout,)),
    ]


def items() -> list:
    return [Phrase(page, template, tuple(constant(n) for n in names))
            for page, template, names in PHRASES] + tuner_defaults()


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    return docgen.main(items(), COMMAND, argv)


if __name__ == "__main__":
    sys.exit(main())
