"""Every output of the FMUs, bit for bit, against golden/fingerprints.json (keso_asmc/paper/fingerprint.py)."""
import pytest

from keso_asmc.paper import fingerprint


def test_every_output_of_the_fmus_is_bit_for_bit_the_recorded_one():
    """Guards the crate layout: moving code between crates must keep every output bit for bit.

    Recomputes the fingerprints (sha256 of the float64 samples, and their count) of every run
    of `python -m keso_asmc.paper all`, of the runs the FMU tests compare against
    (test_fmi2.py, test_kesoasmc.py, test_plant_fmus.py, test_engines.py) and of the C smoke
    harness fmu-tests/smoke/fmu_loop.c (FMI 3.0 and 2.0, native), from the FMUs in dist/ (or
    $KESO_ASMC_DIST), and compares them with golden/fingerprints.json, recorded before the
    restructure. Not a tolerance: one changed bit in one sample fails, naming the signal.

    When a later change alters behaviour on purpose, regenerate the file with
    `python -m keso_asmc.paper fingerprint --write` and say so in the commit
    message (which outputs change, and why)."""
    missing = fingerprint.missing_fmus()
    if missing:
        pytest.skip(f"FMUs missing ({', '.join(p.name for p in missing)} in {missing[0].parent}): "
                    "build them with `cargo run --release -p xtask -- fmu`")
    golden = fingerprint.load()
    got = fingerprint.compute(progress=None)
    diff = fingerprint.differences(golden, got)
    assert not diff, (
        f"{len(diff)} of {len(golden)} fingerprints differ from {fingerprint.GOLDEN} "
        "(regenerate with `python -m keso_asmc.paper fingerprint --write` only if the change is "
        "meant to alter behaviour):\n" + "\n".join(diff)
    )
